"""The CLI's output piped into a reader that closes early (`| head`) ends the
command quietly with exit 0, as ``ros2`` commands do: no BrokenPipeError traceback."""

import subprocess

import pytest

from conftest import tactile_arm_cmd, wait_for_log

pytestmark = pytest.mark.process


def _piped(procs, command: str, reader: str, timeout: float = 120.0):
    """``command | reader`` in bash; the command's own exit status and its stderr."""
    script = f'{command} 2>"$ERR" | {reader} >/dev/null; echo "${{PIPESTATUS[0]}}"'
    out = subprocess.run(['bash', '-c', f'ERR=$(mktemp); {script}; cat "$ERR"; rm -f "$ERR"'],
                         env=procs.env, capture_output=True, text=True, timeout=timeout,
                         stdin=subprocess.DEVNULL)
    code, _, err = out.stdout.partition('\n')
    return int(code), err


# readers that close before the command writes (closing stdin at once) or after one line
READERS = {'closed at once': 'exec 0<&-', 'head -1': 'head -1'}


@pytest.mark.parametrize('reader', sorted(READERS))
@pytest.mark.parametrize('args', [['param', 'specs', 'arm_driver'],
                                  ['param', 'specs', 'admittance_controller'],
                                  ['--help']])
def test_a_reader_that_closes_early_ends_the_command_quietly(procs, args, reader):
    command = ' '.join(tactile_arm_cmd() + args)
    code, err = _piped(procs, command, READERS[reader])
    assert 'Traceback' not in err and 'BrokenPipeError' not in err, err
    assert code == 0, (code, err)


def test_topic_echo_into_head_ends_quietly_while_a_driver_publishes(procs):
    driver = procs.start(tactile_arm_cmd() + ['run', 'arm_driver'], name='arm_driver')
    wait_for_log(procs, driver, ['the world runs'], 60.0)   # publishing: echo finds the topic
    command = ' '.join(tactile_arm_cmd() + ['topic', 'echo', '/joint_states'])
    code, err = _piped(procs, command, 'head -5')
    assert 'Traceback' not in err and 'BrokenPipeError' not in err, err
    assert code == 0, (code, err)
    assert driver.poll() is None
