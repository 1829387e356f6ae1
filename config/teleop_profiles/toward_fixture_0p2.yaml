# Paper 001, Sec. IV-B / Table I: joint 1 (the base) at a constant 0.2 rad/s toward the
# force-gauge fixture (positive joint-1 velocity moves the link toward the gauge), for ever.
type: constant_speed
name: toward_fixture_0p2
n_joints: 6
joint: 0            # 0-based: the paper's joint 1
speed: 0.2          # rad/s
start_time: 0.0     # s at rest first
ramp: 0.0           # s to reach the speed
duration: .inf      # s at speed
