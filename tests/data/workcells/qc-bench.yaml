# yaml-language-server: $schema=../../../schemas/workcell.schema.json
# The thesis' quality-control bench (docs/workcell.md walks through it).
reachflow: 1
name: qc-bench

x-area: &area {radius: 0.08, height: 0.10}

sensor: {type: replay, positions: sessions/qc.csv}
frame:
  sensor_position: [0.0, 0.0, 1.0]
  sensor_rpy_deg: [0.0, 6.0, 0.0]

areas:
  N:      {<<: *area, center: [0.30, 0.00, 0.80]}
  QC1_in: {<<: *area, center: [0.70, -0.35, 0.80], critical: true}
  QC1_out: {<<: *area, center: [0.70, 0.35, 0.80], critical: true, radius: 0.06}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.08}
prediction:
  library: motions/qc.npz
  learn: online

robot: {type: fake-arm, speed: 0.6}
joint_states:
  home:    [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  qc1_in:  [0.9, -1.2, 1.8, -2.1, -1.571, 0.0]
  qc1_out: [-0.9, -1.2, 1.8, -2.1, -1.571, 0]
motions:
  home_to_qc1: [home, qc1_in]
  qc1_to_out: [qc1_in, qc1_out, home]
critical_map:
  qc1_in: QC1_in
  qc1_out: QC1_out
  home: null
task: {type: cycle, resume_after_s: 2.5, motions: [home_to_qc1, qc1_to_out]}

outputs:
  - {type: event-log, path: run.jsonl}
  - {type: event-log, path: hands.jsonl, hands: true}
