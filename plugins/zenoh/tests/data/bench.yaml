# The workcell the zenoh plugin's tests and benchmarks split in two: the demo bench
# (workcells/demo.yaml) without its plot and library file. The tests write session.csv
# beside a copy of it with `reachflow simulate`, and swap the sensor for the receiving run.
reachflow: 1
name: zenoh-bench

sensor: {type: replay, positions: session.csv}

areas:                      # workcell frame, metres; the operator stands at -x
  N:   {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  QC1: {center: [0.815, -0.445, 0.80], radius: 0.08, height: 0.10, critical: true}
  QC2: {center: [0.815, 0.445, 0.80], radius: 0.08, height: 0.10, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.08}
prediction:
  learn: online
  method: fused

robot: {type: kinematic, speed: 1.0}
joint_states:               # radians; the kinematic robot needs no real kinematics
  home:        [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  product_in:  [-1.2, -1.3, 1.9, -2.2, -1.571, 0.0]
  product_out: [1.2, -1.3, 1.9, -2.2, -1.571, 0.0]
  qc1_in:      [-0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
  qc1_out:     [-0.4, -1.1, 1.7, -2.1, -1.571, 0.0]
  qc2_in:      [0.4, -1.1, 1.7, -2.1, -1.571, 0.0]
  qc2_out:     [0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
motions:                    # routes the quality-control task uses between locations
  in_to_qc1:  [product_in, home, qc1_in]
  in_to_qc2:  [product_in, home, qc2_in]
  qc1_to_out: [qc1_out, home, product_out]
  qc2_to_out: [qc2_out, home, product_out]
critical_map:               # joint state -> the key-area the robot reaches into there
  qc1_in: QC1
  qc1_out: QC1
  qc2_in: QC2
  qc2_out: QC2

task:
  type: quality-control
  resume_after_s: 1.0
  product_in: product_in
  product_out: product_out
  stations:
    - {in: qc1_in, out: qc1_out, inspect_s: 4.0}
    - {in: qc2_in, out: qc2_out, inspect_s: 4.0}

