# admittance_controller parameters for the whole-sensitive 4-DOF arm (paper 000) with the
# contact force vector of the taxel + torque path: every joint is compliant (Eqs. 3-6 on the
# full diagonal), J_c at the contact point on whichever link it is (contact_body: auto).
# Used by `tactile-arm experiment whole-arm-collision` (docs/experiments.md); the node takes it
# with --ros-args --params-file. Ranges: `tactile-arm param specs admittance_controller`.
#
# M, C, K (not in paper 000; derived from paper 001's values): paper 001's c = 5 N m s/rad on
# joint 1 with the moment arm l_f = 0.5 m is a Cartesian admittance at the contact of
# b = l_f^2 / c = 0.05 m/(N s), time constant M/C = 0.15 / 5 = 30 ms. Here C_ii = l_i^2 / b with a
# reference moment arm per joint: 0.30 m for the shoulder joints J1, J2 (shoulder to elbow,
# between the two patches), 0.15 m for J3, J4 (elbow to the forearm patch's middle row), and
# M_ii = 0.03 s x C_ii; K = 0 (paper 001). A diagonal C cannot give one admittance everywhere:
# at the upper arm's mid patch (0.16 m from the shoulder) b is 0.014 m/(N s), at the forearm's
# (0.45 m from the shoulder) about 0.16 m/(N s) along the lifting direction.
admittance_controller:
  ros__parameters:
    scenario: whole_arm_4dof_obstacle   # the model for J_c (the arm is the same in every variant)
    link: soft                      # the whole arm has one variant per scenario
    contact_body: auto              # x_c on the nearest link: upper_arm or forearm
    strategy: reactive              # reactive (Eqs. 3-6) | stop | none
    inertia: [0.054, 0.054, 0.0135, 0.0135]   # M diagonal = 0.03 s x C
    damping: [1.8, 1.8, 0.45, 0.45]           # C diagonal = l_i^2 / 0.05 m/(N s)
    stiffness: [0.0, 0.0, 0.0, 0.0]           # K = 0
    eps_c: 0.4                      # N, Eq. 6 switch: twice the skin's 0.2 N region floor
    velocity_limit: 1.5             # rad/s, the whole arm's joint speed limit
    feedback: desired
    undriven: hold
    release: latched
    release_hold: 0.1
    settle_velocity: 0.001
    command_tolerance: 0.01
    contact_source: estimate        # /contact/wrench + /contact/point of the taxel path
    contact_rate_hz: 100.0          # the taxel skin's frame rate
    contact_timeout_periods: 3.0
    moving_velocity: 0.01
    observer_gain: 50.0
    observer_threshold_Nm: 2.0
    max_estimate_age_s: 0.1         # [0.001, 10] s from the latest joint state
    max_estimate_force_N: 150.0     # [0.01, 1e5] N; the taxel skin: above the driver's 100 N protective stop
    max_point_outside_m: 0.01       # [0.0005, 10] m outside the arm at rest
    max_point_inside_m: 0.03        # [0.0005, 10] m inside (the skin pressed in)
    max_pull_ratio: 0.0             # [-1, 1] F.n/|F| along the outward normal at x_c: refused beyond (a contact pushes)
    max_observer_disagreement_Nm: 1.0  # [0, 1000] N m |tau_c - r| on a driven joint (the torque sensors); 0: off
    observer_check_s: 0.1           # [0, 10] s the two may disagree before the hold
    safe_speed_m_s: 0.25            # [0.001, 10] the reaction at x_c (ISO 10218-1)
    joint_states_per_command: 1     # a command per 500 Hz joint state (the batch: 500 Hz)
    operator_timeout_s: 0.03
    diagnostics_period_s: 1.0
    thread_priority: 50             # [0, 99] SCHED_FIFO of its threads; 0: the normal scheduler
