# yaml-language-server: $schema=../../schemas/workcell.schema.json
#
# Evaluation layout: CLOSELY SPACED targets, the hard case (PREDICTION-NOTES.md: real
# operators reaching for 7–8 targets 10–20 cm apart). Six targets on a table in a 2×3
# grid 15 cm apart, plus a rest area 25 cm in front of the grid. The far row (towards the
# robot) is critical; the near row is neutral, so wrong calls between neighbouring
# critical targets and false stops on neighbouring neutral ones both show. Reaches to the
# far row pass above the near row. A simulated operator makes 120 task-like reaches.
#
#   reachflow eval workcells/eval/dense-15cm.yaml
reachflow: 1
name: eval-dense-15cm

sensor:
  type: simulated-operator
  seed: 105
  reaches: 120

areas:                      # workcell frame, metres; table at 0.8 m
  rest:   {center: [0.30, 0.00, 0.80], radius: 0.06, height: 0.10}
  near_R: {center: [0.55, -0.15, 0.80], radius: 0.06, height: 0.10}
  near_M: {center: [0.55, 0.00, 0.80], radius: 0.06, height: 0.10}
  near_L: {center: [0.55, 0.15, 0.80], radius: 0.06, height: 0.10}
  far_R:  {center: [0.70, -0.15, 0.80], radius: 0.06, height: 0.10, critical: true}
  far_M:  {center: [0.70, 0.00, 0.80], radius: 0.06, height: 0.10, critical: true}
  far_L:  {center: [0.70, 0.15, 0.80], radius: 0.06, height: 0.10, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.05}
prediction: {method: fused}
