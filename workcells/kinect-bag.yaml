# yaml-language-server: $schema=../schemas/workcell.schema.json
#
# The same bench from a recorded ROS bag of a Kinect (ROS 1 `.bag` or a ROS 2 bag folder,
# as the ROS freenect driver publishes it): colour and registered depth are paired by
# time (`slop_s`), the intrinsics come from the bag's CameraInfo (a pinhole localizer
# without fx/fy/cx/cy uses them). The summary reports frames paired and dropped.
#
#   reachflow run workcells/kinect-bag.yaml
#   reachflow eval workcells/kinect-bag.yaml
reachflow: 1
name: qc-bench-kinect-bag

sensor:
  type: replay
  bag: recordings/bench.bag               # relative to this file
  color_topic: /camera/rgb/image_color
  depth_topic: /camera/depth_registered/image_raw
  slop_s: 0.02
pose_model: {type: mediapipe-pose, keypoint: right_wrist}
localizer: {method: pinhole}
frame:
  sensor_position: [-0.40, 0.00, 1.00]
  sensor_rpy_deg: [0.0, 6.0, 0.0]

areas:
  N:      {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  QC1_in: {center: [0.70, -0.35, 0.80], radius: 0.08, height: 0.10, critical: true}
  QC2_in: {center: [0.70, 0.35, 0.80], radius: 0.08, height: 0.10, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.08}
prediction: {method: fused}
