# The operator in the loop, over and over (`tactile-arm bench graph`): joint 1 toward the
# force-gauge fixture at 0.2 rad/s for 1 s (the TacLink meets the gauge and the controller
# reacts), back at -0.2 rad/s for 0.4 s, 0.4 s at rest, again. With the controller's
# `release: command` the reaction ends when the operator turns back, so every cycle has a
# collision.
type: segments
name: press_cycle
start_velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
after: repeat
segments:
  - {duration: 1.0, velocity: [0.2, 0.0, 0.0, 0.0, 0.0, 0.0]}
  - {duration: 0.4, velocity: [-0.2, 0.0, 0.0, 0.0, 0.0, 0.0]}
  - {duration: 0.4, velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
