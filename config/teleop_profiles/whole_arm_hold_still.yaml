# The whole-sensitive 4-DOF arm (whole_arm_4dof*): zero joint velocity for ever, the operator
# holding still (the start profile of the whole-arm collision graph run, until its observer
# sees every stream).
type: segments
name: whole_arm_hold_still
segments:
  - {duration: .inf, velocity: [0.0, 0.0, 0.0, 0.0]}
