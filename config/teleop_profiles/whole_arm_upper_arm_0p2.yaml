# The whole-arm collision experiment, upper-arm condition at 0.2 rad/s (docs/experiments.md,
# "Whole-arm compliance"): the shoulder pitch J1 at a constant 0.2 rad/s; positive J1 lifts the
# arm, driving the upper arm into the post of whole_arm_4dof_obstacle; for ever.
type: constant_speed
name: whole_arm_upper_arm_0p2
n_joints: 4
joint: 0            # 0-based: shoulder_pitch
speed: 0.2          # rad/s
start_time: 0.0     # s at rest first
ramp: 0.0           # s to reach the speed
duration: .inf      # s at speed
