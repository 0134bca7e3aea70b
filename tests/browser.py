"""Test helper: the explorer served in a subprocess and a headless system Chromium (Playwright).

Shared by the browser tests (tests/test_views_explorer_browser.py, test_views_explorer_page.py).
A test module imports the fixtures it uses, ``from browser import browser, page, server``,
and `needs_chromium` as its ``pytestmark``: the tests skip, saying so, only when no
Chromium exists or Playwright is not installed. The server runs as
``python -m jaxsusp.views.explorer --no-browser`` (what ``jaxsusp explore`` runs), once per
test session.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from typing import NamedTuple

import pytest

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
WAIT_MS = 300_000  # a cold compile on a loaded 2-core machine takes minutes
VIEWPORT = {"width": 1400, "height": 1000}

needs_chromium = pytest.mark.skipif(
    not os.path.exists(CHROMIUM),
    reason=f"no Chromium at {CHROMIUM}: install it with `apt-get install -y chromium`",
)


def import_playwright():
    """``playwright.sync_api``, or skip the calling module when Playwright is missing."""
    return pytest.importorskip("playwright.sync_api", reason="needs the playwright package")


class Served(NamedTuple):
    """A running explorer: its URL, the seconds it took to answer, and its log file."""

    url: str
    startup_s: float
    log: Path

    def log_tail(self, n: int = 3000) -> str:
        return self.log.read_text()[-n:]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


_SHARED: dict = {}


def _once(request, key, start):
    """``start()``'s value, made once per process and stopped when the session ends.

    A fixture imported into two test modules is two fixtures to pytest, each with its
    own session-scoped value; this keeps one server and one browser for both.
    ``start()`` returns (value, stop).
    """
    if key not in _SHARED:
        value, stop = start()
        _SHARED[key] = value

        def cleanup():
            _SHARED.pop(key, None)
            stop()

        request.config.add_cleanup(cleanup)
    return _SHARED[key]


def _start_server(log: Path):
    port = _free_port()
    env = {**os.environ, "TF_CPP_MIN_LOG_LEVEL": "3"}
    cmd = [sys.executable, "-m", "jaxsusp.views.explorer", "--port", str(port), "--no-browser"]
    t0 = time.perf_counter()
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env)

    def stop():
        proc.terminate()
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()

    url = f"http://localhost:{port}/"
    try:
        while True:
            try:
                urllib.request.urlopen(url, timeout=5).read()
                break
            except OSError:
                assert proc.poll() is None, log.read_text()[-3000:]
                assert time.perf_counter() - t0 < WAIT_MS / 1e3, "server did not start"
                time.sleep(0.2)
    except BaseException:
        stop()
        raise
    return Served(url, time.perf_counter() - t0, log), stop


@pytest.fixture(scope="session")
def server(request, tmp_path_factory):
    """The explorer served on a free port until the session ends (`Served`)."""
    return _once(
        request, "server", lambda: _start_server(tmp_path_factory.mktemp("explorer") / "server.log")
    )


def _start_browser():
    playwright = import_playwright().sync_playwright().start()
    b = playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)

    def stop():
        b.close()
        playwright.stop()

    return b, stop


@pytest.fixture(scope="session")
def browser(request):
    """A headless Chromium for the session."""
    return _once(request, "browser", _start_browser)


@pytest.fixture
def page(browser):
    """A fresh 1400 x 1000 page, closed after the test."""
    page = browser.new_page(viewport=VIEWPORT)
    yield page
    page.close()


def text(page, q: str) -> str:
    """The text of the page's first element with ``data-q=q`` (a number or a field)."""
    return page.locator(f"[data-q={q}]").first.inner_text()


def open_page(page, url: str) -> float:
    """Open ``url`` and wait for the numbers; the seconds it took."""
    t0 = time.perf_counter()
    page.goto(url, timeout=WAIT_MS)  # the first load may wait for a compile, under load
    page.wait_for_selector("[data-q=U]", timeout=WAIT_MS)
    return time.perf_counter() - t0
