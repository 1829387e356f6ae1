# A segments profile: 0.5 s at rest, 2 s toward the fixture at 0.1 rad/s (ramped over 0.1 s),
# 2 s back at -0.1 rad/s, then zero.
type: segments
name: approach_and_retreat
start_velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
after: zero
segments:
  - {duration: 0.5, velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
  - {duration: 2.0, velocity: [0.1, 0.0, 0.0, 0.0, 0.0, 0.0], ramp: 0.1}
  - {duration: 2.0, velocity: [-0.1, 0.0, 0.0, 0.0, 0.0, 0.0], ramp: 0.1}
