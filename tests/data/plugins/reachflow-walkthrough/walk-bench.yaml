# walk-bench.yaml
# The walkthrough's sensor, robot and output with the built-in cycle task:
#   reachflow run walk-bench.yaml --events run.jsonl
reachflow: 1
name: walk-bench

sensor: {type: walk-between, order: [N, Q1, N, Q2], laps: 4, dwell_s: 0.8}

areas:
  N:  {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  Q1: {center: [0.80, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}
  Q2: {center: [0.80, 0.40, 0.80], radius: 0.08, height: 0.10, critical: true}

robot: {type: walk-robot, segment_s: 0.5}
joint_states:
  home: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  q1:   [-0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
  q2:   [0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
motions:
  to_q1: [home, q1]
  back1: [q1, home]
  to_q2: [home, q2]
  back2: [q2, home]
critical_map: {q1: Q1, q2: Q2}
task: {type: cycle, resume_after_s: 0.5}

outputs:
  - {type: walk-stops, path: stops.csv}
