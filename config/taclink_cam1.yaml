# TacLink cam1 calibration: ROS camera_info YAML, equidistant fisheye (Kannala-Brandt).
# Read by taclink_camera (published as /taclink/cam1/camera_info) and the TacLink estimator.
# On the barrel axis at z = 260 mm (the free end), looking -z (frames: docs/taclink.md).
# The default lens of tactile_arm/taclink/camera.py: f = 94 px at 320x240, k1 = -0.06;
# taclink_camera scales it to its width x height.
image_width: 320
image_height: 240
camera_name: taclink_cam1
camera_matrix:
  rows: 3
  cols: 3
  data: [94.0, 0.0, 159.5, 0.0, 94.0, 119.5, 0.0, 0.0, 1.0]
distortion_model: equidistant
distortion_coefficients:
  rows: 1
  cols: 4
  data: [-0.06, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [94.0, 0.0, 159.5, 0.0, 0.0, 94.0, 119.5, 0.0, 0.0, 0.0, 1.0, 0.0]
