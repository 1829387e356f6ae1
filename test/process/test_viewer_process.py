"""`tactile-arm view` as a user starts it (issue 12): a bad parameter is refused with its reason;
beside a running driver the page is served at the address ``/viewer/url`` names, and images of
the wrong encoding are refused and counted on /diagnostics, the page going on."""

import time
import urllib.request

import pytest

from conftest import tactile_arm_cmd

pytestmark = pytest.mark.process


def test_view_refuses_an_unknown_plot_joint(procs):
    out = procs.run(tactile_arm_cmd() + ['view', '--port', '0', 'plot_joints:=nope'],
                    timeout=120)
    assert out.returncode == 2, out.stdout + out.stderr
    assert 'plot_joints: no joint nope' in out.stdout + out.stderr


def test_view_serves_the_page_and_refuses_a_wrong_camera_image(procs):
    procs.start(tactile_arm_cmd() + ['run', 'arm_driver'], name='driver')
    viewer = procs.start(tactile_arm_cmd() + ['view', '--port', '0'], name='viewer')
    url = procs.run(tactile_arm_cmd() + ['topic', 'echo', '/viewer/url', '--once', '--field',
                                         'data', '--timeout', '90'], timeout=120)
    assert url.returncode == 0, url.stdout + url.stderr + procs.log(viewer)[-2000:]
    address = next(line.strip().strip("'") for line in url.stdout.splitlines()
                   if line.strip().strip("'").startswith('http'))
    assert address.startswith('http://127.0.0.1:'), address
    with urllib.request.urlopen(address, timeout=30) as page:
        body = page.read()
    assert page.status == 200 and b'<html' in body[:2000].lower()

    bad = procs.start(tactile_arm_cmd() + [
        'topic', 'pub', '/taclink/cam0/image_raw', 'sensor_msgs/msg/Image',
        '{encoding: rgb8, width: 2, height: 1, step: 6, data: [1, 2, 3, 4, 5, 6]}', '-r', '20'],
        name='bad_image')
    end = time.monotonic() + 60.0
    refused = 0
    while time.monotonic() < end and not refused:
        diag = procs.run(tactile_arm_cmd() + ['topic', 'echo', '/diagnostics', '--count', '8',
                                              '--timeout', '30'], timeout=60)
        for block in diag.stdout.split('---'):
            if "name: 'viewer: page'" in block and 'cam0_refused' in block:
                line = block[block.index('cam0_refused'):].splitlines()[0]
                refused = int(line.split("value: '")[1].split("'")[0])
    procs.stop(bad)
    assert refused >= 1, diag.stdout[-3000:]
    assert 'refused: rgb8 2x1, want mono8' in procs.log(viewer)
    assert viewer.poll() is None, procs.log(viewer)[-2000:]
