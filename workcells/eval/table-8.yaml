# yaml-language-server: $schema=../../schemas/workcell.schema.json
#
# Evaluation layout: a REAL-LIKE dense table bench, the harder case of issue #6. A
# seated operator reaches from a rest spot to eight small targets (4.5 cm radii) in two
# arcs, 12-20 cm apart: five on an arc 27 cm from rest, three on an arc 41 cm from it,
# so reaches to the outer arc pass between or above inner targets. Quick, low reaches
# as in table-7.yaml; every target critical. A stand-in for the real operator's
# 8-target tracks that the project does not hold.
#
#   reachflow eval workcells/eval/table-8.yaml
reachflow: 1
name: eval-table-8

sensor:
  type: simulated-operator
  seed: 108
  reaches: 120
  reach_s: [0.7, 1.2]
  lift_m: [0.02, 0.06]
  dwell_s: [0.3, 1.2]

areas:                      # workcell frame, metres; table at 0.8 m
  rest: {center: [0.300, 0.000, 0.80], radius: 0.045, height: 0.10}
  i1:   {center: [0.474, -0.207, 0.80], radius: 0.045, height: 0.10, critical: true}
  i2:   {center: [0.545, -0.114, 0.80], radius: 0.045, height: 0.10, critical: true}
  i3:   {center: [0.570, 0.000, 0.80], radius: 0.045, height: 0.10, critical: true}
  i4:   {center: [0.545, 0.114, 0.80], radius: 0.045, height: 0.10, critical: true}
  i5:   {center: [0.474, 0.207, 0.80], radius: 0.045, height: 0.10, critical: true}
  o1:   {center: [0.655, -0.205, 0.80], radius: 0.045, height: 0.10, critical: true}
  o2:   {center: [0.710, 0.000, 0.80], radius: 0.045, height: 0.10, critical: true}
  o3:   {center: [0.655, 0.205, 0.80], radius: 0.045, height: 0.10, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.05}
prediction: {method: fused}
