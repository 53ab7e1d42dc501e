# yaml-language-server: $schema=../../../schemas/workcell.schema.json
#
# Calibration without hardware: `reachflow teach base` on the simulated cell. A
# simulated Kinect (pybullet-camera) watches the pybullet UR10, which carries a green
# ball of 3 cm radius on its TCP (8 cm out from the flange); the colour-marker pose
# model finds the ball, the localizer places it, and the robot reports its TCP. At each
# prompt, type the name of a joint state below to move the simulated arm there:
#
#   reachflow teach base plugins/pybullet/examples/teach-base-sim.yaml --marker-radius 0.03
#
# The scene is built from this file, so the base taught here is the base written here,
# up to the measurement's error (about 2 mm at 1.5-2.6 m from the camera).
reachflow: 1
name: teach-base-sim

sensor: {type: pybullet-camera, fps: 10}
pose_model: {type: colour-marker, color: [30, 150, 45], tolerance: 60}  # the ball as shaded
localizer: {method: pinhole, window_px: 2}  # 5x5 px, well inside the ball's image
frame:                      # the Kinect on a pole left of the bench, 30 degrees down
  sensor_position: [-0.7, -0.5, 1.4]
  sensor_rpy_deg: [0.0, 30.58, 23.2]

areas:
  N: {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}

robot:
  type: pybullet
  base_position: [0.7, 0.1, 0.0]
  base_rpy_deg: [0.0, 0.0, 25.0]
  tcp_offset_m: [0.0, 0.0, 0.08]      # the ball's centre, in the flange frame
  tool_marker: {radius_m: 0.03, rgb: [40, 200, 60]}
joint_states:               # radians; spots spread over the camera's view, ball in sight
  s1: [3.4515, -0.9020, 1.2165, -0.5908, -0.0004, 0.0]
  s2: [3.1722, -0.8993, 0.6925, -0.8174, -1.7332, 0.0]
  s3: [2.4075, -1.4636, 1.3328, -2.3221, 1.9278, 0.0]
  s4: [4.2389, -1.9917, 1.9617, -0.7201, 1.2895, 0.0]
  s5: [2.6829, -1.8222, 1.8084, -0.7374, 0.0428, 0.0]
  s6: [3.8996, -2.1962, 1.8004, -2.4328, 0.9186, 0.0]
