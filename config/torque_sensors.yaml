# torque_sensors parameters. Ranges and descriptions: tactile_arm/torque/node_config.py
# (`tactile-arm param specs torque_sensors` lists them); a bad value is refused with the reason.
# The sensor model: tactile_arm/torque/optical_sensor.py, docs/whole_arm.md.
torque_sensors:
  ros__parameters:
    joints: shoulder_pitch,shoulder_roll,upper_arm_yaw,elbow   # the paper's J1..J4, in order
    calibration_file: ''            # '' = the installed config/torque_calibration.yaml
    noise_std_v: 0.001              # [0, 1] V rms on the photo-interrupter output
    seed: 1                         # joint i uses seed + i (the calibration used 0)
    diagnostics_period_s: 1.0       # [0.1, 10]
    thread_priority: 50             # [0, 99] SCHED_FIFO of its threads; 0: the normal scheduler
