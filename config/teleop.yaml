# teleop parameters. Ranges and descriptions: tactile_arm/control/node_config.py
# (`tactile-arm param specs teleop` lists them); a bad value is refused with the reason.
teleop:
  ros__parameters:
    mode: scripted                  # scripted | interactive (needs a tty on stdin)
    profile_file: ''                # a path or a name in config/teleop_profiles/; '': hold still
    rate_hz: 100.0                  # [1, 5000] on the node clock (an operator: <= 100 Hz)
    n_joints: 6                     # [1, 12]
    jog_joint: 0                    # [0, 11] interactive: 0 = joint 1
    jog_speed: 0.2                  # [0, 3.14159] rad/s
    jog_speed_step: 0.05            # [0.001, 1] rad/s per [ or ]
    max_jog_speed: 1.0              # [0.01, 3.14159] rad/s
    status_rate_hz: 5.0             # [0, 50] operator status line; 0: off
    diagnostics_period_s: 1.0       # [0.1, 10] wall s
