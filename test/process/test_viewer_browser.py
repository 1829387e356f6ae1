"""The web viewer in a real browser (issue 12): the launched graph with ``viewer:=true``, the
page loaded by Debian's chromium driven by Playwright, as an operator would open it.

What the page draws is read from its pixels: the arm and the gauge in their MJCF colours, the
estimated contact force as a magenta arrow (a colour no geom has). The arrow must appear while
the operator holds the TacLink pressed on the gauge (the controller's strategy ``none``: the
operator's command passes) and go away once the operator drives the arm off it. Every request
the page makes is recorded: nothing may leave the machine (no CDN).
``TACTILE_ARM_VIEWER_SCREENSHOT=PATH`` keeps the screenshot taken during the contact
(docs/viewer.png is one).

The graph runs in sim time at 0.25x here: this machine has no GPU, so chromium renders WebGL in
software (SwiftShader), and beside the real-time graph (150-165 % of the 2 cores at rest) the page
took 40-75 s to draw its first frame. The viewer's cost at real time, with a browser connected,
is `tactile-arm bench graph --viewer` (docs/viewer.md).
"""

import os
import re
import time
from typing import List
from urllib.parse import urlparse

import cv2
import numpy as np
import pytest

from conftest import tactile_arm_cmd
from tactile_arm.cli.browser import BrowserPage, viewer_url

pytestmark = pytest.mark.process
SLOW = ['use_sim_time:=true', '--set', 'arm_driver.real_time_factor=0.25']
# still for 1 s first (4 s of wall time: the teleop's first commands are lost until the
# controller's subscription matches, and a press cut short never reached the gauge); then
# joint 1 toward the gauge: the first touch after 0.06 rad (mjcf_gen.FIXTURE_OFFSET_RAD), then
# 0.02 rad more (10 mm into the skin at the 0.5 m lever arm), held
PRESS = ('type: segments\nname: press_and_hold\nafter: hold\nsegments:\n'
         '  - {duration: 1.0, velocity: [0, 0, 0, 0, 0, 0]}\n'
         '  - {duration: 0.4, velocity: [0.2, 0, 0, 0, 0, 0]}\n'
         '  - {duration: .inf, velocity: [0, 0, 0, 0, 0, 0]}\n')


def magenta(image: np.ndarray) -> int:
    """Pixels of the estimate arrow's colour (BGR image): red and blue high, green well below
    them (also seen through the TacLink's translucent shell, which whitens it)."""
    b, g, r = (image[..., i].astype(int) for i in range(3))
    return int(np.count_nonzero((r > 140) & (b > 140) & (g < np.minimum(r, b) - 60)))


def fixture_orange(image: np.ndarray) -> int:
    """Pixels of the gauge fixture's colour (MJCF rgba 0.9 0.4 0.2)."""
    b, g, r = (image[..., i].astype(int) for i in range(3))
    return int(np.count_nonzero((r > 120) & (r > g + 50) & (g > b + 15) & (b < 0.55 * r)))


def arm_grey_blue(image: np.ndarray) -> int:
    """Pixels of the UR5e's links (MJCF rgba 0.55 0.6 0.65): blue above red, unsaturated."""
    b, g, r = (image[..., i].astype(int) for i in range(3))
    return int(np.count_nonzero((b > r + 12) & (b < r + 60) & (g >= r) & (g <= b) & (r > 40)))


class Page:
    """The viewer's page in a headless chromium, every request it makes recorded and any that
    leaves the machine refused (``external``)."""

    def __init__(self, url: str) -> None:
        self.external: List[str] = []
        host = urlparse(url).netloc

        def route(r) -> None:
            where = urlparse(r.request.url)
            if where.scheme in ('data', 'blob') or where.netloc == host:
                r.continue_()
            else:
                self.external.append(r.request.url)
                r.abort()
        self.browser = BrowserPage(url, route=route, timeout_s=60.0)
        self.page = self.browser.page

    def shot(self) -> np.ndarray:
        # a page screenshot clipped to the 3D view: it does not wait for the element to be
        # "stable" over two frames, which takes seconds in software WebGL on a busy machine
        box = self.page.locator('canvas[data-engine]').first.bounding_box(timeout=90_000)
        png = self.page.screenshot(clip=box, timeout=90_000)
        return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)

    def text(self) -> str:
        return self.page.inner_text('body')

    def wait(self, predicate, timeout: float, what: str, period: float = 0.2):
        end = time.monotonic() + timeout
        last = None
        while time.monotonic() < end:
            last = self.shot()
            if predicate(last):
                return last
            time.sleep(period)
        counts = (None if last is None else
                  f'magenta {magenta(last)}, fixture {fixture_orange(last)}, arm '
                  f'{arm_grey_blue(last)}')
        pytest.fail(f'{what}: not seen in {timeout:g} s (last: {counts}; page: '
                    f'{self.text()[:300]!r})')


def test_the_page_draws_the_arm_and_the_contact_arrow_comes_and_goes(procs, tmp_path):
    launch = procs.start(tactile_arm_cmd() + ['launch', 'ur5e_taclink', 'viewer:=true',
                                              'viewer_port:=0', 'strategy:=none'] + SLOW,
                         name='launch')
    end = time.monotonic() + 90.0
    url = None
    while url is None and time.monotonic() < end:
        assert launch.poll() is None, procs.log(launch)[-3000:]
        url = viewer_url(procs.log(launch))
        time.sleep(0.2)
    assert url, procs.log(launch)[-3000:]

    view = Page(url)              # the page loaded, its 3D view there
    try:
        view.page.wait_for_function(
            "document.body.innerText.includes('controller: pass_through')",
            timeout=60_000)
        # the arm and the gauge are drawn; no contact arrow at rest
        rest = view.wait(lambda im: fixture_orange(im) > 200 and arm_grey_blue(im) > 2000,
                         30.0, 'the arm and the gauge on the page')
        assert magenta(rest) == 0
        figures = [f'at rest: arm {arm_grey_blue(rest)} px, gauge {fixture_orange(rest)} px']

        # the operator presses the TacLink into the gauge and holds it there (strategy none:
        # the operator's command passes, as when the reaction is off): the arrow appears
        press = tmp_path / 'press.yaml'
        press.write_text(PRESS)
        teleop = procs.start(tactile_arm_cmd() + [
            'run', 'teleop', '--ros-args', '-p', f'profile_file:={press}', '-p',
            'use_sim_time:=true'], name='teleop')
        contact = view.wait(lambda im: magenta(im) > 40, 120.0, 'the contact arrow')
        figures.append(f'in contact: arrow {magenta(contact)} px')
        keep = os.environ.get('TACTILE_ARM_VIEWER_SCREENSHOT')
        if keep:
            close = view.page.locator('.mantine-Notification-closeButton')
            if close.count():                   # "software WebGL" (no GPU here)
                close.first.click()
            time.sleep(3.0)
            view.page.screenshot(path=keep)
        assert not re.search(r'f_c: 0\.000 N', view.text()), view.text()[:300]
        procs.stop(teleop)
        away = tmp_path / 'away.yaml'
        away.write_text('type: constant_speed\nname: away\nn_joints: 6\njoint: 0\n'
                        'speed: -0.2\nstart_time: 0.0\nramp: 0.0\nduration: .inf\n')
        procs.start(tactile_arm_cmd() + ['run', 'teleop', '--ros-args', '-p',
                                         f'profile_file:={away}', '-p',
                                         'use_sim_time:=true'], name='teleop_away')
        # the arm leaves the gauge: the arrow goes and stays gone
        view.wait(lambda im: magenta(im) == 0, 60.0, 'the contact arrow gone')
        time.sleep(1.0)
        after = view.shot()
        figures.append(f'after: arrow {magenta(after)} px, arm {arm_grey_blue(after)} px')
        print('; '.join(figures))
        assert magenta(after) == 0 and arm_grey_blue(after) > 2000
        assert view.external == [], view.external
    finally:
        view.browser.close()
    assert launch.poll() is None, procs.log(launch)[-3000:]
