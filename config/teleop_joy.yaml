# teleop mode:=joy: a gamepad's sensor_msgs/Joy (ROS's `joy` node on /joy) -> the operator's
# joint velocities qd_c. Read by tactile_arm/control/teleop_inputs.py (JoyMapping), which
# refuses unknown keys. Indices as the joy node numbers them (an Xbox-style pad on Linux:
# axes 0/1 left stick x/y, 3/4 right stick x/y; buttons 0 A, 4 LB, 5 RB).
axes:                     # each: Joy.axes[axis] (-1..1) x scale rad/s -> qd_c[joint] (0-based)
- {axis: 0, joint: 0, scale: -0.4}   # left stick left/right: joint 1 (the base), 0.4 rad/s
- {axis: 1, joint: 1, scale: 0.4}    # left stick up/down: joint 2
- {axis: 4, joint: 2, scale: 0.4}    # right stick up/down: joint 3
deadman_button: 4         # must be held (LB): released, or the pad silent, is zero velocity
resume_button: 0          # A: resume after a reaction (the controller's ~/clear)
deadzone: 0.05            # |axis| below this is zero
# a pad silent for the teleop's input_timeout_s (0.1 s) commands zero velocity
