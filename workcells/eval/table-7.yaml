# yaml-language-server: $schema=../../schemas/workcell.schema.json
#
# Evaluation layout: a REAL-LIKE table bench, the case of issue #6. A seated operator
# reaches from a rest spot to seven targets on an arc 36 cm from it, 14-18 cm apart,
# and back, with the quick, low reaches of a person at a table: 0.3-0.5 s from leaving
# the rest rim to entering the target (reach_s), the hand lifted 2-6 cm. Every target
# is critical (a robot serves them all), so each reach out is judged and each reach back
# to rest counts false stops. The sensor is the default, fitted to a real RGB-D camera
# and pose model (docs/sensor-noise.md); paths are persistent, as real people's are.
# A stand-in for the real operator's 7-target tracks that the project does not hold.
#
#   reachflow eval workcells/eval/table-7.yaml
reachflow: 1
name: eval-table-7

sensor:
  type: simulated-operator
  seed: 107
  reaches: 120
  reach_s: [0.7, 1.2]
  lift_m: [0.02, 0.06]
  dwell_s: [0.3, 1.2]

areas:                      # workcell frame, metres; table at 0.8 m
  rest: {center: [0.300, 0.000, 0.80], radius: 0.05, height: 0.10}
  t1:   {center: [0.375, -0.352, 0.80], radius: 0.05, height: 0.10, critical: true}
  t2:   {center: [0.531, -0.276, 0.80], radius: 0.05, height: 0.10, critical: true}
  t3:   {center: [0.621, -0.163, 0.80], radius: 0.05, height: 0.10, critical: true}
  t4:   {center: [0.660, 0.000, 0.80], radius: 0.05, height: 0.10, critical: true}
  t5:   {center: [0.631, 0.141, 0.80], radius: 0.05, height: 0.10, critical: true}
  t6:   {center: [0.522, 0.284, 0.80], radius: 0.05, height: 0.10, critical: true}
  t7:   {center: [0.393, 0.348, 0.80], radius: 0.05, height: 0.10, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.05}
prediction: {method: fused}
