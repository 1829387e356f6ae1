# scene parameters. Ranges and descriptions: tactile_arm/viz/node_config.py
# (`tactile-arm param specs scene` lists them); a bad value is refused with the reason.
scene:
  ros__parameters:
    scenario: ur5e_taclink          # ur5e_taclink | whole_arm_4dof | whole_arm_4dof_obstacle
    link: soft                      # soft | stiff (ur5e_taclink)
    rate_hz: 10.0                   # [1, 100] /scene/markers, wall clock
    force_scale_m_per_N: 0.1        # [0.001, 10] arrow length per newton
    diagnostics_period_s: 1.0       # [0.1, 10] wall s
