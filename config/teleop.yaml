# teleop parameters. Ranges and descriptions: tactile_arm/control/node_config.py
# (`tactile-arm param specs teleop` lists them); a bad value is refused with the reason.
teleop:
  ros__parameters:
    mode: scripted                  # scripted | interactive (a tty) | master | joy
    profile_file: ''                # a path or a name in config/teleop_profiles/; '': hold still
    rate_hz: 100.0                  # [1, 5000] on the node clock (an operator: <= 100 Hz)
    n_joints: 6                     # [1, 12]
    jog_joint: 0                    # [0, 11] interactive: 0 = joint 1
    jog_speed: 0.2                  # [0, 3.14159] rad/s
    jog_speed_step: 0.05            # [0.001, 1] rad/s per [ or ]
    max_jog_speed: 1.0              # [0.01, 3.14159] rad/s: also bounds master and joy
    joints: shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,wrist_3_joint
    master_joints: ''               # master: the leader's names; '': as joints
    master_scale: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]     # [-10, 10] q_t = scale q_m + offset
    master_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]    # [-6.3, 6.3] rad
    master_gain: 10.0               # [0.1, 100] 1/s on q_t - q (+ the master's velocity)
    input_timeout_s: 0.1            # [0.01, 1] s: a silent master or pad commands zero
    joy_config: teleop_joy.yaml     # joy: axes, deadman and resume buttons
    status_rate_hz: 5.0             # [0, 50] operator status line; 0: off
    diagnostics_period_s: 1.0       # [0.1, 10] wall s
