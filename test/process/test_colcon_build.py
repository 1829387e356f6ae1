"""A real colcon build of the package in a temporary workspace: the ament layout lands."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
pytestmark = [pytest.mark.process, pytest.mark.slow]


def _node_executables():
    ns = {}
    text = (ROOT / 'setup.py').read_text()
    start = text.index('NODE_EXECUTABLES = [')
    exec(text[start:text.index(']', start) + 1], ns)   # the list literal of setup.py
    return sorted(ns['NODE_EXECUTABLES'])


def test_colcon_build_installs_the_ament_layout_and_every_executable_starts(tmp_path, ros_env):
    colcon = Path(sys.prefix) / 'bin' / 'colcon'
    assert colcon.exists(), 'colcon is not installed in the venv'
    src = tmp_path / 'ws' / 'src' / 'tactile_arm'
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'build', 'install', 'log', '__pycache__', '*.egg-info', 'bags'))
    env = dict(ros_env)
    env['PATH'] = f'{Path(sys.prefix) / "bin"}:{env.get("PATH", "")}'
    out = subprocess.run([str(colcon), 'build'],
                         cwd=tmp_path / 'ws', env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    prefix = tmp_path / 'ws' / 'install' / 'tactile_arm'
    share = prefix / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'tactile_arm').is_file()
    assert (share / 'tactile_arm' / 'package.xml').is_file()
    assert (share / 'tactile_arm' / 'config' / 'arm_driver.yaml').is_file()
    assert (share / 'tactile_arm' / 'models' / 'ur5e_taclink.xml').is_file()
    assert (share / 'tactile_arm' / 'launch' / 'ur5e_taclink.launch.yaml').is_file()
    lib = prefix / 'lib' / 'tactile_arm'
    executables = _node_executables()
    assert executables and 'arm_driver' in executables
    # The colcon install must be used, not the venv's copy of the package.
    run_env = dict(env)
    site = next((prefix / 'lib').glob('python3*/site-packages'))
    run_env['PYTHONPATH'] = f'{site}:{run_env.get("PYTHONPATH", "")}'
    run_env['AMENT_PREFIX_PATH'] = f'{prefix}:{run_env.get("AMENT_PREFIX_PATH", "")}'
    for name in executables:
        exe = lib / name
        assert exe.is_file() and os.access(exe, os.X_OK), f'{name} missing in {lib}'
        # Every node starts (and refuses a parameter override it does not know how to take):
        proc = subprocess.Popen([str(exe)], env=run_env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, start_new_session=True)
        try:
            proc.wait(5.0)
            output = proc.stdout.read()
            pytest.fail(f'{name} exited with {proc.returncode} on start:\n{output[-2000:]}')
        except subprocess.TimeoutExpired:
            pass    # still running after 5 s: it started
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, 2)
                try:
                    proc.wait(10)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, 9)
                    proc.wait()
        assert proc.returncode == 0, f'{name} did not stop cleanly on SIGINT'
    # the installed package is the one colcon built
    check = subprocess.run([sys.executable, '-c',
                            'import tactile_arm; print(tactile_arm.__file__)'],
                           env=run_env, capture_output=True, text=True, timeout=60,
                           cwd=tmp_path)
    assert str(site) in check.stdout
