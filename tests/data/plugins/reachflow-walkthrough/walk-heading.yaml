# walk-heading.yaml
# The walkthrough's prediction method on the walkthrough's sensor; no robot:
#   reachflow run walk-heading.yaml --events run.jsonl
reachflow: 1
name: walk-heading

sensor: {type: walk-between, order: [N, Q1, N, Q2], laps: 3}

areas:
  N:  {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  Q1: {center: [0.80, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}
  Q2: {center: [0.80, 0.40, 0.80], radius: 0.08, height: 0.10, critical: true}

prediction:
  method: walk-heading
  options: {margin_deg: 15}
