"""Perception: RGB-D frames → keypoint pixel → 3-D hand position in the workcell frame.

The stages of DESIGN.md's run graph between a frame-producing sensor and the tracker:
:mod:`frames` (the data), :mod:`projection` (pixel + depth → sensor-frame point, and the
sensor → workcell transform), :mod:`localize` (robust depth around a keypoint),
:mod:`pipeline` (latest-first frame processing with per-stage timing).
"""
