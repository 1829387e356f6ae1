# viewer parameters. Ranges and descriptions: tactile_arm/viz/node_config.py
# (`tactile-arm param specs viewer` lists them); a bad value is refused with the reason.
# `tactile-arm view` (or the launch files' viewer:=true) serves the page: docs/viewer.md.
viewer:
  ros__parameters:
    scenario: ur5e_taclink          # ur5e_taclink | whole_arm_4dof | whole_arm_4dof_obstacle
    link: soft                      # soft | stiff (ur5e_taclink)
    host: 127.0.0.1                 # 0.0.0.0: every interface (no authentication: trusted networks only)
    port: 8080                      # [0, 65535] 0: a free port; taken: the next free one (~/url says)
    rate_hz: 10.0                   # [1, 60] frames a second to the page, wall clock
    image_rate_hz: 5.0              # [0, 30] TacLink camera images a second (0: none)
    plot_rate_hz: 2.0               # [0.2, 30] redraws of the plots a second (sampled at rate_hz)
    window_s: 10.0                  # [1, 120] length of the live plots
    plot_joints: ''                 # qd_c, qd_d of these joints (empty: the first joint)
    force_scale_m_per_N: 0.2        # [0.001, 10] arrow length per newton (0.5 N: 10 cm, out of the gauge's pad)
    diagnostics_period_s: 1.0       # [0.1, 10] wall s
