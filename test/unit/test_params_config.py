"""Parameter specs, validation, and the config/ files against their specs."""

from pathlib import Path

import pytest
import yaml

from tactile_arm.cli.param import NODE_SPECS, node_specs
from tactile_arm.params import ParamSpec, validate, validate_all
from tactile_arm.sim.driver_config import (
    ARM_DRIVER_PARAMS, check_driver_params, start_positions, world_config)

ROOT = Path(__file__).resolve().parents[2]


def test_validate_gives_a_reason_for_each_kind_of_bad_value():
    rate = ParamSpec('rate', 1.0, 'a rate', min_value=0.5, max_value=2.0)
    assert validate(rate, 1.5) is None
    assert 'below its minimum' in validate(rate, 0.1)
    assert 'above its maximum' in validate(rate, 3.0)
    assert 'finite' in validate(rate, float('nan'))
    assert 'number' in validate(rate, 'fast')
    mode = ParamSpec('mode', 'a', 'a mode', choices=('a', 'b'))
    assert 'not one of' in validate(mode, 'c')
    flag = ParamSpec('flag', True, 'a flag')
    assert 'bool' in validate(flag, 1)
    count = ParamSpec('count', 2, 'a count', min_value=1)
    assert 'integer' in validate(count, 2.5)
    gains = ParamSpec('gains', [1.0, 2.0], 'gains', min_value=0.0, length=2)
    assert 'needs 2 values' in validate(gains, [1.0])
    assert 'finite numbers' in validate(gains, [1.0, float('inf')])
    assert validate(gains, [0.5, 0.7]) is None


def test_every_config_file_matches_its_node_specs():
    seen = set()
    for path in sorted((ROOT / 'config').glob('*.yaml')):
        doc = yaml.safe_load(path.read_text())
        for node, body in doc.items():
            if not isinstance(body, dict) or 'ros__parameters' not in body:
                continue
            if node not in NODE_SPECS:
                continue
            seen.add(node)
            specs = node_specs(node)
            values = body['ros__parameters']
            problems = validate_all(specs, values)
            assert not problems, f'{path.name}: {problems}'
            floats = [s.name for s in specs if s.kind is float and s.name in values]
            for name in floats:   # rcl refuses an integer for a double parameter
                assert isinstance(values[name], float), f'{path.name}: write {name} as a float'
    assert 'arm_driver' in seen


def test_arm_driver_defaults_build_a_world_config():
    values = {s.name: s.default for s in ARM_DRIVER_PARAMS}
    cfg = world_config(values)
    assert cfg.timestep == pytest.approx(0.001)
    assert cfg.scenario == 'ur5e_taclink'
    for spec in ARM_DRIVER_PARAMS:
        assert validate(spec, spec.default) is None, spec.name
        assert spec.description


def test_arm_driver_start_positions_one_per_joint_of_the_scenario():
    values = {s.name: s.default for s in ARM_DRIVER_PARAMS}
    assert start_positions(values) is None and check_driver_params(values) is None
    whole = dict(values, scenario='whole_arm_4dof_obstacle', start_positions='1.55, 0, 0,0')
    assert start_positions(whole) == [1.55, 0.0, 0.0, 0.0]
    assert '4 finite numbers' in check_driver_params(dict(whole, start_positions='1.55,0,0'))
    assert 'comma-separated' in check_driver_params(dict(whole, start_positions='1.55,x,0,0'))
    assert '4 finite numbers' in check_driver_params(dict(whole, start_positions='nan,0,0,0'))


# --- params files and typos (issue 11) -----------------------------------------------------

def test_params_files_are_found_among_the_ros_arguments_only():
    from tactile_arm.ros.parameters import params_files
    argv = ['node', '--params-file', 'not_ros.yaml', '--ros-args', '-p', 'a:=1',
            '--params-file', 'a.yaml', '--', 'x', '--ros-args', '--params-file', 'b.yaml']
    assert params_files(argv) == ['a.yaml', 'b.yaml']


@pytest.mark.parametrize('key, node, applies', [
    ('admittance_controller', '/admittance_controller', True),
    ('admitance_controller', '/admittance_controller', False),
    ('/**', '/ns/arm_driver', True),
    ('/ns/arm_driver', '/ns/arm_driver', True),
    ('/ns/arm_driver', '/arm_driver', False),
    ('/*/arm_driver', '/ns/arm_driver', True),
    ('arm_driver', '/ns/arm_driver', True),
    ('/**/arm_driver', '/arm_driver', True),
])
def test_a_params_file_section_applies_as_rcl_matches_node_names(key, node, applies):
    from tactile_arm.ros.parameters import section_applies
    assert section_applies(key, node) is applies


def test_broken_and_misaddressed_params_files_give_one_line_reasons(tmp_path):
    from tactile_arm.ros.parameters import (
        check_params_files, load_params_file, ParameterError)
    cases = {'missing.yaml': None, 'syntax.yaml': 'a:\n  b: [1\n', 'list.yaml': '- 1\n',
             'empty.yaml': ''}
    reasons = {}
    for name, text in cases.items():
        if text is not None:
            (tmp_path / name).write_text(text)
        with pytest.raises(ParameterError) as err:
            load_params_file(str(tmp_path / name))
        reasons[name] = str(err.value)
        assert '\n' not in reasons[name]
    assert 'no such file' in reasons['missing.yaml']
    assert 'not YAML at line 3' in reasons['syntax.yaml']
    assert 'needs node sections' in reasons['list.yaml'] and 'needs node' in reasons['empty.yaml']
    typo = tmp_path / 'typo.yaml'
    typo.write_text('admitance_controller:\n  ros__parameters:\n    eps_c: 0.3\n')
    with pytest.raises(ParameterError, match="did you mean 'admittance_controller'"):
        check_params_files([str(typo)], ['/admittance_controller'])
    check_params_files([str(typo)], ['/admitance_controller'])      # its own node: fine
    check_params_files([str(ROOT / 'config' / 'arm_driver.yaml')], ['/arm_driver'])
