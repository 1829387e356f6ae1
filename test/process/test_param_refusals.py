"""Mistyped and broken parameters are refused at start (exit 2) with a one-line reason naming
the nearest known name, as a user meets them: ``tactile-arm run`` with ``-p`` and
``--params-file``, and ``tactile-arm launch --set`` (issue 11)."""

import pytest

from conftest import tactile_arm_cmd

pytestmark = pytest.mark.process
UP = 60.0


def test_typos_and_broken_params_files_are_refused_with_a_reason(procs, tmp_path):
    typo = tmp_path / 'typo.yaml'
    typo.write_text('admittance_controller:\n  ros__parameters:\n'
                    '    dampign: [5.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n')
    mixed = tmp_path / 'mixed.yaml'           # YAML, but rcl refuses a list of mixed types
    mixed.write_text('admittance_controller:\n  ros__parameters:\n    damping: [5.0, 0, 0]\n')
    node_key = tmp_path / 'node_key.yaml'
    node_key.write_text('admitance_controller:\n  ros__parameters:\n    eps_c: 0.27\n')
    broken = tmp_path / 'broken.yaml'
    broken.write_text('admittance_controller:\n  ros__parameters:\n    eps_c: [0.27\n')
    good = tmp_path / 'good.yaml'
    good.write_text('/**:\n  ros__parameters:\n    eps_c: 0.3\n')

    def run(node, *ros_args):
        return tactile_arm_cmd() + ['run', node, '--ros-args'] + list(ros_args)
    cases = {
        'params_typo': (run('admittance_controller', '--params-file', str(typo)),
                        "has no parameter 'dampign' (did you mean 'damping'?)"),
        'cli_typo': (run('arm_driver', '-p', 'max_contact_forc_N:=5.0'),
                     "has no parameter 'max_contact_forc_N' (did you mean "
                     "'max_contact_force_N'?)"),
        'node_key': (run('admittance_controller', '--params-file', str(node_key)),
                     f"params file {node_key} has no section for /admittance_controller: its "
                     "node keys are admitance_controller (did you mean "
                     "'admittance_controller'?)"),
        'yaml_error': (run('admittance_controller', '--params-file', str(broken)),
                       f'params file {broken}: not YAML at line'),
        'rcl_refuses': (run('admittance_controller', '--params-file', str(mixed)),
                        "cannot start: bad ROS arguments: failed to initialize rcl: Couldn't "
                        'parse params file'),
        'missing': (run('admittance_controller', '--params-file', str(tmp_path / 'nope.yaml')),
                    f'params file {tmp_path / "nope.yaml"}: no such file'),
        'launch_set': (tactile_arm_cmd() + ['launch', 'ur5e_taclink', 'sensing:=false',
                                            '--duration', '20', '--set',
                                            'admittance_controller.dampign=5.0'],
                       "has no parameter 'dampign' (did you mean 'damping'?)"),
    }
    running = {k: procs.start(cmd, name=k) for k, (cmd, _) in cases.items()}
    fine = procs.start(run('admittance_controller', '--params-file', str(good)), name='good')
    for key, proc in running.items():
        rc = proc.wait(UP + 30)
        log = procs.log(proc)
        assert cases[key][1] in log, f'{key}: {log[-2000:]}'
        assert 'Traceback' not in log and 'RCLError' not in log, f'{key}: {log[-2000:]}'
        if key == 'launch_set':
            assert rc != 0, log[-2000:]
        else:
            assert rc == 2, f'{key}: rc {rc}: {log[-2000:]}'
    assert fine.poll() is None, procs.log(fine)
