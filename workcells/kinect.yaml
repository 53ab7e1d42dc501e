# yaml-language-server: $schema=../schemas/workcell.schema.json
#
# A real bench: a Kinect v1 on a 1 m post at the operator's side of the bench, looking
# across it and tilted 6 degrees down (the thesis' mounting), BlazePose finding the
# right wrist, the thesis' field-of-view equations placing it in 3-D. Predict-only as
# written: add a robot (see workcells/quality-control-sim.yaml for the keys, and
# plugins/ur/README.md for a UR over RTDE) when the predictions look right.
#
#   reachflow run workcells/kinect.yaml --events run.jsonl
#   reachflow record workcells/kinect.yaml session/     # then replay: sensor: {type: replay, frames: session}
#   reachflow teach areas workcells/kinect.yaml         # hold the hand over each spot
#
# Measure the sensor pose (`frame:`) with a tape: position of the sensor's optical centre
# in the workcell frame, then its pitch (positive: looking down) and yaw.
reachflow: 1
name: qc-bench-kinect

sensor: {type: kinect, device: 0, tilt_deg: 0, led: green}
pose_model: {type: mediapipe-pose, keypoint: right_wrist}
localizer: {method: fov, fov_deg: [57, 43]}
frame:
  sensor_position: [-0.40, 0.00, 1.00]   # metres: behind the operator's side of the bench
  sensor_rpy_deg: [0.0, 6.0, 0.0]        # looking along +x, 6 degrees down

areas:                      # workcell frame, metres; table top at 0.8 m
  N:      {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  QC1_in: {center: [0.70, -0.35, 0.80], radius: 0.08, height: 0.10, critical: true}
  QC2_in: {center: [0.70, 0.35, 0.80], radius: 0.08, height: 0.10, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.08}
prediction:
  library: motions.npz      # learnt motions persist here, beside this file
  learn: online
  method: fused

outputs:
  - {type: event-log, path: run.jsonl}
