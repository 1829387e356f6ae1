# The whole-arm operator in the loop, over and over (`tactile-arm bench graph --scenario
# whole_arm_collision`): the shoulder pitch J1 at 0.2 rad/s into the padded post for 1 s (the
# upper arm's skin meets it and the controller reacts), back at -0.2 rad/s for 0.4 s, 0.4 s at
# rest, again (with the controller's `release: command`).
type: segments
name: whole_arm_press_cycle
start_velocity: [0.0, 0.0, 0.0, 0.0]
after: repeat
segments:
  - {duration: 1.0, velocity: [0.2, 0.0, 0.0, 0.0]}
  - {duration: 0.4, velocity: [-0.2, 0.0, 0.0, 0.0]}
  - {duration: 0.4, velocity: [0.0, 0.0, 0.0, 0.0]}
