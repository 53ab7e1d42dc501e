# yaml-language-server: $schema=../../schemas/workcell.schema.json
#
# Evaluation layout: the thesis' quality-control bench, MEDIUM separation (thesis 5.4):
# N→Right 49 cm, N→Left 68 cm, Right↔Left 61 cm. N is neutral; Right and Left are the
# two quality-control stations the robot also reaches into (critical). Centres solve that
# triangle with Right and Left at the same distance from the sensor.
# A simulated operator makes 80 task-like reaches; no robot.
#
#   reachflow eval workcells/eval/qc-medium.yaml
reachflow: 1
name: eval-qc-medium

sensor:
  type: simulated-operator
  seed: 102
  reaches: 80

areas:                      # workcell frame, metres; table at 0.8 m
  N:     {center: [0.300, 0.000, 0.80], radius: 0.08, height: 0.10}
  Right: {center: [0.774, -0.123, 0.80], radius: 0.08, height: 0.10, critical: true}
  Left:  {center: [0.774, 0.487, 0.80], radius: 0.08, height: 0.10, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.08}
prediction: {method: fused}
