# force_estimator parameters. Ranges and descriptions: tactile_arm/estimation/node_config.py
# (`tactile-arm param specs force_estimator` lists them); a bad value is refused with the reason.
# Common parameters have no prefix; the taxel path's (paper 000) start with taxel_.
force_estimator:
  ros__parameters:
    sources: taxel                  # comma-separated estimation paths; known: taxel
    model: whole_arm_4dof           # MJCF for kinematics, J_c and the model torques
    joints: shoulder_pitch,shoulder_roll,upper_arm_yaw,elbow
    max_input_age_s: 0.1            # [0.001, 10] inputs lagging the newest by more are stale
    use_acceleration: true          # M qdd in the model torques (false: quasi-static)
    acceleration_filter_s: 0.0      # [0, 1] low-pass of the differentiated velocities
    diagnostics_period_s: 1.0       # [0.1, 10]
    thread_priority: 50             # [0, 99] SCHED_FIFO of its threads; 0: the normal scheduler
    taxel_patches: upper_arm,forearm
    taxel_noise_threshold: 20.0     # counts: 5 x the skin's noise std
    taxel_min_peak_intensity: 40.0  # counts
    taxel_min_region_sum: 100.0     # counts (~0.2 N at 500 counts/N)
    taxel_unobservable: skin_normal # skin_normal | link_axis | none
    taxel_skin_force_std_N: 0.05    # trust in the skin's normal force
    taxel_axial_force_std_N: 2.0    # prior on the force along the link axis
    taxel_min_moment_arm_m: 0.001   # singular values of J_c^T below this: unobservable
    taxel_spread_model: gaussian    # the skin model (as taxel_skin's)
    taxel_spread_mm: 15.0
    taxel_counts_per_newton: 500.0
    taxel_intensity_bits: 12
