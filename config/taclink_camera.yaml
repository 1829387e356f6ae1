# taclink_camera parameters. Ranges and descriptions: tactile_arm/taclink/node_config.py
# (`tactile-arm param specs taclink_camera` lists them); a bad value is refused with the reason.
# The camera model, the renderer and where each number comes from: docs/taclink.md.
taclink_camera:
  ros__parameters:
    width: 320                          # [16, 2048] px; the calibration is scaled to it
    height: 240                         # [16, 2048] px
    cam0_calibration: taclink_cam0.yaml # camera_info YAML, relative to the package config/
    cam1_calibration: taclink_cam1.yaml
    noise_sigma: 2.5                    # [0, 50] grey levels of Gaussian sensor noise
    psf_sigma_px: 0.5                   # [0.1, 3] lens blur
    brightness: 235.0                   # [1, 255] grey level of a large marker near the camera
    seed: 0                             # noise seed (cam1: seed + 7919)
    reuse_tolerance_m: 5.0e-05          # [0, 0.001] re-stamp markers that moved more (0: all)
    max_node_displacement_m: 0.04       # [0.001, 0.5] |d_i| beyond this: cloud refused
    diagnostics_period_s: 1.0           # [0.1, 10]
    thread_priority: 50                 # [0, 99] SCHED_FIFO of its threads; 0: the normal scheduler
