# taxel_skin parameters. Ranges and descriptions: tactile_arm/skin/node_config.py
# (`tactile-arm param specs taxel_skin` lists them); a bad value is refused with the reason.
# The model of the skin and where each number comes from: tactile_arm/skin/taxel.py, docs/whole_arm.md.
taxel_skin:
  ros__parameters:
    patches: upper_arm,forearm      # /sim/skin/<patch>/contacts -> /skin/<patch>/taxels
    model: whole_arm_4dof           # MJCF with the <patch>_skin cylinders and patch_<patch> sites
    rate_hz: 100.0                  # [1, 1000] images per patch per sim second
    spread_model: gaussian          # gaussian | boussinesq
    spread_mm: 15.0                 # [1, 100] cover spread (assumption)
    counts_per_newton: 500.0        # [1, 1e5] sensitivity (assumption)
    intensity_bits: 12              # [1, 16] 0..4095 (Table 1 needs >= 11 bits)
    noise_std_counts: 4.0           # [0, 1000] additive Gaussian noise
    seed: 0                         # patch i uses seed + i
    max_input_age_s: 0.05           # [0.001, 10] older contacts give no image
    diagnostics_period_s: 1.0       # [0.1, 10]
    thread_priority: 50             # [0, 99] SCHED_FIFO of its threads; 0: the normal scheduler
