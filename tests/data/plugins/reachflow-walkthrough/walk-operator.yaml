# walk-operator.yaml
# The walkthrough's operator at the quality-control bench, with the pybullet robot:
#   reachflow run walk-operator.yaml --events run.jsonl
reachflow: 1
name: walk-operator

sensor: {type: walk-operator, duration_s: 25, seed: 1}

areas:   # as in workcells/quality-control-sim.yaml: the operator at -x, the robot at +x
  N:       {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  QC1_in:  {center: [0.85, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}
  QC1_out: {center: [0.55, -0.55, 0.80], radius: 0.08, height: 0.10, critical: true}
  QC2_in:  {center: [0.85, 0.40, 0.80], radius: 0.08, height: 0.10, critical: true}
  QC2_out: {center: [0.55, 0.55, 0.80], radius: 0.08, height: 0.10, critical: true}

robot: {type: pybullet, speed: 1.0, base_position: [1.35, 0.0, 0.72]}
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

task:
  type: quality-control
  resume_after_s: 1.0
  home: home
  product_in: product_in
  product_out: product_out
  stations:
    - {in: qc1_in, out: qc1_out, inspect_s: 1.0}
    - {in: qc2_in, out: qc2_out, inspect_s: 1.0}
