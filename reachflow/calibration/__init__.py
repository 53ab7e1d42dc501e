"""Calibration: putting the sensor and the robot into the workcell frame.

``reachflow teach frame`` finds an ArUco marker in the sensor's colour frames and
solves the sensor's pose from it (:mod:`.aruco`, :mod:`.sensor_pose`);
``reachflow teach base`` pairs the tool positions a robot reports with the positions
the sensor sees and solves the robot base's pose by least squares (:mod:`.base_fit`).
Both rest on the rigid-transform arithmetic of :mod:`.rigid`. OpenCV is imported only
by the modules that detect markers, and only when they run.
"""
