"""A real browser on the viewer's page: Debian's chromium, headless, driven by Playwright.

Used by ``tactile-arm bench graph --browser`` (the graph's figures with the page open) and by the
viewer's browser test. Playwright's own browser download is not used (nor reachable here): it
drives the system chromium through ``executable_path``. Without a GPU, chromium renders WebGL in
software (SwiftShader), which is what these flags allow.
"""

import re
import shutil
from typing import Any, Callable, Optional

CHROMIUM_ARGS = ('--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
                 '--ignore-gpu-blocklist')
VIEWER_URL = re.compile(r'viewer of \S+ at (http://[0-9.]+:[0-9]+)')


def chromium_path() -> str:
    """The system chromium; RuntimeError naming the install step when it is missing."""
    path = shutil.which('chromium') or shutil.which('chromium-browser')
    if not path:
        raise RuntimeError('chromium is missing: apt-get install chromium (scripts/bootstrap '
                           'test installs it)')
    return path


def viewer_url(log_text: str) -> Optional[str]:
    """The page's address from a viewer's (or a launch's) log, or None."""
    found = VIEWER_URL.search(log_text)
    return found.group(1) if found else None


class BrowserPage:
    """One headless chromium with the page at ``url`` open, until :meth:`close`."""

    def __init__(self, url: str, width: int = 960, height: int = 600,
                 timeout_s: float = 120.0, route: Optional[Callable[[Any], None]] = None
                 ) -> None:
        """``route``, when given, sees every request the page makes (Playwright's
        ``page.route('**/*', route)``), from the first one on."""
        try:
            from playwright.sync_api import sync_playwright
        except ImportError as exc:
            raise RuntimeError('the browser needs Playwright\'s Python package '
                               '(requirements-test.txt)') from exc
        self._pw = sync_playwright().start()
        try:
            self.browser = self._pw.chromium.launch(executable_path=chromium_path(),
                                                    args=list(CHROMIUM_ARGS))
            self.page = self.browser.new_page(viewport={'width': width, 'height': height})
            if route is not None:
                self.page.route('**/*', route)
            self.page.goto(url, wait_until='load', timeout=1e3 * timeout_s)
            self.page.wait_for_selector('canvas[data-engine]', timeout=1e3 * timeout_s)
        except Exception:
            self._pw.stop()
            raise

    def close(self) -> None:
        try:
            self.browser.close()
        finally:
            self._pw.stop()
