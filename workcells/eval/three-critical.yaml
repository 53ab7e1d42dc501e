# yaml-language-server: $schema=../../schemas/workcell.schema.json
#
# Evaluation layout: THREE critical areas (the thesis' 1-, 2- and 3-critical-area tests,
# 5.4). A neutral N and three stations the robot also reaches into, on an arc 55 cm
# from N at -40°, 0° and +40°: neighbouring stations are 38 cm apart. The thesis found
# that with three critical areas the prediction needed more of the reach to settle.
# A simulated operator makes 100 task-like reaches; no robot.
#
#   reachflow eval workcells/eval/three-critical.yaml
reachflow: 1
name: eval-three-critical

sensor:
  type: simulated-operator
  seed: 104
  reaches: 100

areas:                      # workcell frame, metres; table at 0.8 m
  N:      {center: [0.300, 0.000, 0.80], radius: 0.08, height: 0.10}
  Right:  {center: [0.721, -0.354, 0.80], radius: 0.08, height: 0.10, critical: true}
  Middle: {center: [0.850, 0.000, 0.80], radius: 0.08, height: 0.10, critical: true}
  Left:   {center: [0.721, 0.354, 0.80], radius: 0.08, height: 0.10, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.08}
prediction: {method: fused}
