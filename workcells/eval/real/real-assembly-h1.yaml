# yaml-language-server: $schema=../../../schemas/workcell.schema.json
#
# Evaluation set from a REAL operator: the right wrist of one person
# assembling LEGO objects at a table, seen by a RealSense D415 with OpenPose
# (human-assembly data, Intelligent Control Lab, MIT licence: LICENSE beside this
# file, provenance in README.md). Trials, in order, 5 s of lost samples between them:
#   Task1/Human1/trial1, Task1/Human1/trial2, Task2/Human1/trial1, Task2/Human1/trial2
#   Task3/Human1/trial1, Task3/Human1/trial2, Task4/Human1/trial1, Task4/Human1/trial2
#   Task5/Human1/trial1, Task5/Human1/trial2
# Rows timed at 30 Hz (estimated from the reaches: docs/sensor-noise.md).
# Positions are in the sensor frame of DESIGN.md (x forward from the camera, y left,
# z up; the camera taken as level), converted from its optical frame by x = z_o,
# y = -x_o, z = -y_o: the CSV is in the workcell frame, no frame: block. The pose
# model's gross errors (keypoint on the background or a fixed spot) are lost samples.
#
# Areas are taught where the wrist dwelt (smoothed speed below 0.045 m/s for
# 0.3 s): 1.5-cm cylinders placed where most dwells fall (at least 5),
# 1 cm clear of each other. Neutral, the operator's own places:
#   rest (where the trials start) and assembly (where the hand keeps coming back to).
# Critical, where the hand fetches pieces from (a robot would serve them too):
#   spot1. The reaches are a few centimetres long, so
# tracking.min_distance_m is half the shortest distance between two centres.
# 68 reaches are judged. Regenerate (deterministic) with:
#   .venv/bin/python tools/human_assembly_eval.py ../shared/data/human-assembly --human 1 --side right --name real-assembly-h1
#
#   reachflow eval workcells/eval/real/real-assembly-h1.yaml
reachflow: 1
name: eval-real-assembly-h1

sensor: {type: replay, positions: real-assembly-h1.csv}

areas:                      # workcell frame (= sensor frame), metres
  rest:     {center: [0.718, 0.165, -0.085], radius: 0.015, height: 0.030}
  assembly: {center: [0.716, 0.078, -0.029], radius: 0.015, height: 0.030}
  spot1:    {center: [0.699, 0.115, -0.039], radius: 0.015, height: 0.030, critical: true}

tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.02}
prediction: {method: fused}
