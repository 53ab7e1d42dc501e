# yaml-language-server: $schema=../schemas/workcell.schema.json
#
# The thesis' quality-control task in simulation, with no hardware: a UR10 in PyBullet
# carries products from product_in to two QC stations and from their out slots to
# product_out (or straight through when both stations are busy), while a simulated
# operator, in closed loop with the robot and the supervisor, takes products from the
# in slots, inspects them at N and puts them into the out slots. reachflow sees the
# operator only through a simulated Kinect (irregular rate, jitter, dropouts, outliers).
# The operator is not polite: inspecting takes them about 1.5-3 s, so they often wait for
# the robot, and with `impatience` 0.7 (the default) they reach for a product the robot
# is still bringing, or into an out slot it is about to clear. `absent: true` on the
# sensor runs the same cell with nobody at the bench (the reference for idle time).
#
#   reachflow run workcells/quality-control-sim.yaml
#   reachflow run workcells/quality-control-sim.yaml --no-predict   # the baseline
reachflow: 1
name: quality-control-sim

sensor: {type: pybullet-operator, duration_s: 180, seed: 0}

areas:                      # workcell frame, metres; the operator stands at -x, the robot at +x
  N:       {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  QC1_in:  {center: [0.85, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}
  QC1_out: {center: [0.55, -0.55, 0.80], radius: 0.08, height: 0.10, critical: true}
  QC2_in:  {center: [0.85, 0.40, 0.80], radius: 0.08, height: 0.10, critical: true}
  QC2_out: {center: [0.55, 0.55, 0.80], radius: 0.08, height: 0.10, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.08}
prediction:
  library: ../out/sim/motions.npz
  learn: online
  method: fused

robot: {type: pybullet, speed: 1.0, base_position: [1.35, 0.0, 0.72]}
# Radians. Computed once by plugins/pybullet/tools/qc_joint_states.py: PyBullet's
# calculateInverseKinematics on the plugin's capsule UR10 (base at [1.35, 0, 0.72]),
# flange (tool0) pointing straight down 0.03 m above each slot area's centre, the height
# the operator's hand grasps a product at, so robot and hand really meet in a slot (home:
# flange at [0.95, 0, 1.15]; product_in/out: 0.03 m above [1.25, -/+0.80, 0.80]),
# checked by forward kinematics to within 0.1 mm.
joint_states:
  home:        [-0.4225, -2.0967, 2.3337, -1.8078, -1.5708, 1.1483]
  product_in:  [1.2416, -1.0249, 1.9246, -2.4705, -1.5708, 2.8124]
  product_out: [-1.6512, -1.0249, 1.9244, -2.4702, -1.5708, -0.0804]
  qc1_in:      [0.4158, -1.2052, 2.2558, -2.6213, -1.5708, 1.9866]
  qc1_out:     [0.4326, -0.8334, 1.5551, -2.2926, -1.5708, 2.0034]
  qc2_in:      [-0.9336, -1.2052, 2.2557, -2.6213, -1.5708, 0.6371]
  qc2_out:     [-0.7720, -0.8334, 1.5551, -2.2926, -1.5708, 0.7988]
motions:                    # routes the quality-control task uses between locations
  in_to_qc1:  [product_in, home, qc1_in]
  in_to_qc2:  [product_in, home, qc2_in]
  qc1_to_out: [qc1_out, home, product_out]
  qc2_to_out: [qc2_out, home, product_out]
  qc1_to_in:  [qc1_in, home, product_in]
  qc2_to_in:  [qc2_in, home, product_in]
  qc1_to_qc1_out: [qc1_in, qc1_out]
  qc2_to_qc2_out: [qc2_in, qc2_out]
  qc1_to_qc2_out: [qc1_in, home, qc2_out]
  qc2_to_qc1_out: [qc2_in, home, qc1_out]
  in_to_out:  [product_in, home, product_out]
  out_to_in:  [product_out, home, product_in]
  out_to_qc1_out: [product_out, home, qc1_out]
  out_to_qc2_out: [product_out, home, qc2_out]
critical_map:               # joint state -> the key-area the robot reaches into there
  qc1_in: QC1_in
  qc1_out: QC1_out
  qc2_in: QC2_in
  qc2_out: QC2_out

# Measured over seeds 0-9 x 180 s (contacts total / mean robot_idle_s / mean tasks):
# as below 8 / 20.0 / 20.2 (seed 0: 0 contacts); `redirect: true` 11 / 13.1 / 23.0 (seed 0:
# 2 contacts); nobody at the bench (`absent: true`) 0 / 7.9 / 37.4; --no-predict 38 / 0.0 /
# 25.3. Redirecting stays off: it saves idle time but the default seed is then no longer
# free of contacts (a robot that moves more meets more late reaches).
task:
  type: quality-control
  resume_after_s: 1.0
  redirect: false           # true: do other work instead of waiting for a held slot
  home: home
  product_in: product_in
  product_out: product_out
  stations:
    - {in: qc1_in, out: qc1_out, inspect_s: 1.0}
    - {in: qc2_in, out: qc2_out, inspect_s: 1.0}

outputs:
  - {type: event-log, path: ../out/sim/events.jsonl}
  - {type: timeline-plot, path: ../out/sim/timeline.png, width_s: 60}
