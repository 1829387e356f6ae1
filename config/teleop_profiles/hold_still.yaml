# Zero joint velocity for ever: the operator holds the master arm still.
type: segments
name: hold_still
segments:
  - {duration: .inf, velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
