# admittance_controller parameters. Ranges and descriptions: tactile_arm/control/node_config.py
# (`tactile-arm param specs admittance_controller` lists them); a bad value is refused with the
# reason, at start and at run time. The paper's values (001, Sec. IV-B): M = diag(0.15, 0_5),
# C = diag(5, 0_5), K = 0; eps_c: the force the TacLink recognises (paper: about 0.4 N; the
# sim's calibrated skin: alpha_f x the 5 mm on-threshold = 0.26625 N, contact_force_threshold_N of
# taclink_estimator.yaml). The batch experiments (`tactile-arm experiment`) read this file too:
# what is edited here changes the graph and the batch alike.
admittance_controller:
  ros__parameters:
    scenario: ur5e_taclink          # the driver's scenario (the MJCF for J_c)
    link: soft                      # soft (TacLink) | stiff: the model the driver simulates
    contact_body: taclink           # the body x_c is fixed to (J_c, Eq. 4)
    strategy: reactive              # reactive (Eqs. 3-6) | stop | none
    inertia: [0.15, 0.0, 0.0, 0.0, 0.0, 0.0]    # M diagonal; 0: joint not driven
    damping: [5.0, 0.0, 0.0, 0.0, 0.0, 0.0]     # C diagonal (c = 5)
    stiffness: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # K diagonal (0: no reference position)
    eps_c: 0.26625                  # [0.001, 100] N, Eq. 6 switch (taclink_estimator.yaml)
    velocity_limit: 3.14159         # [0.001, 10] rad/s
    feedback: desired               # desired | measured
    undriven: hold                  # hold | zero
    release: latched                # latched | settled | command | immediate
    release_hold: 0.1               # [0, 10] s
    settle_velocity: 0.001          # [0, 1] rad/s
    command_tolerance: 0.01         # [0, 10] rad/s
    contact_source: estimate        # estimate (/contact/*) | observer (tau-observer)
    contact_rate_hz: 100.0          # [1, 10000] expected estimate rate
    contact_timeout_periods: 3.0    # [1, 100] fail-safe after this many silent periods
    moving_velocity: 0.01           # [0, 1] rad/s
    observer_gain: 50.0             # [0.1, 10000] 1/s
    observer_threshold_Nm: 2.0      # [0.001, 1000] N m on the driven joints
    max_estimate_age_s: 0.1         # [0.001, 10] s from the latest joint state
    max_estimate_force_N: 2.0       # [0.01, 1e5] N; the TacLink: alpha_f at the bone is 1.3 N (taclink_estimator.yaml; the gauge 1.5 N)
    max_point_outside_m: 0.01       # [0.0005, 10] m outside the arm at rest
    max_point_inside_m: 0.03        # [0.0005, 10] m inside (the skin pressed in)
    max_pull_ratio: 0.0             # [-1, 1] F.n/|F| along the outward normal at x_c: refused beyond (a contact pushes)
    max_observer_disagreement_Nm: 0.0  # [0, 1000] N m |tau_c - r| on a driven joint; 0: off (the observer on /joint_states.effort errs by up to 0.96 N m here, docs/control.md)
    observer_check_s: 0.1           # [0, 10] s the two may disagree before the hold
    safe_speed_m_s: 0.25            # [0.001, 10] the reaction at x_c (ISO 10218-1)
    joint_states_per_command: 1     # [1, 100] a command per 500 Hz joint state
    operator_timeout_s: 0.03        # [0.001, 10] sim s: 3 periods of the teleop at 100 Hz
    diagnostics_period_s: 1.0       # [0.1, 10] wall s
    thread_priority: 50             # [0, 99] SCHED_FIFO of its threads; 0: the normal scheduler
