"""Parameters of the ``scene`` node (specs with ranges); pure, no rclpy."""

from tactile_arm.params import ParamSpec

SCENE_PARAMS = (
    ParamSpec('scenario', 'ur5e_taclink',
              'The driver\'s scenario: its MJCF (for the link) and its joints are drawn',
              choices=('ur5e_taclink', 'whole_arm_4dof', 'whole_arm_4dof_obstacle'),
              read_only=True),
    ParamSpec('link', 'soft', 'soft (the TacLink) or stiff (the acrylic pipe), as the driver\'s',
              choices=('soft', 'stiff'), read_only=True),
    ParamSpec('rate_hz', 10.0, 'Rate of /scene/markers (wall clock)', min_value=1.0,
              max_value=100.0, read_only=True),
    ParamSpec('force_scale_m_per_N', 0.1, 'Length of the force arrows per newton (m/N)',
              min_value=0.001, max_value=10.0),
    ParamSpec('diagnostics_period_s', 1.0, 'Period of /diagnostics (wall s)',
              min_value=0.1, max_value=10.0, read_only=True),
)


def scene_model_and_joints(values):
    """(model name, joints) of the scenario and link, as the driver simulates them;
    ValueError when the scenario has no such link."""
    from tactile_arm.sim.world import SCENARIOS
    spec = SCENARIOS[values['scenario']]
    if values['link'] not in spec.models:
        raise ValueError(f'scenario {values["scenario"]} has no link {values["link"]!r}')
    return spec.models[values['link']], spec.joints
