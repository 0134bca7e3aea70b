"""The explorer's screenshots in the docs: ``docs/gallery/explorer.png`` and ``explorer_physical.png``.

Serves the explorer as ``jaxsusp explore`` does (``python -m jaxsusp.views.explorer
--no-browser``), opens each page in a headless system Chromium through Playwright at
1400 x 1000 once its numbers and its line of minima are shown, and saves the
screenshot. The pages are fixed URLs (the paper's design; the physical mode of the
paper's car), so a rerun on another tree shows what changed and nothing else.
An existing image is replaced only with ``--overwrite`` (atomically, once the new
one is complete). The tests never write here: the browser test's screenshot goes to
its own temporary folder.

Usage (from the repository root; needs the ``app`` extra, Playwright and
``apt-get install -y chromium``)::

    python tools/explorer_screenshots.py --overwrite           # both images
    python tools/explorer_screenshots.py --out /tmp/shots      # elsewhere, for a look
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
VIEWPORT = {"width": 1400, "height": 1000}
WAIT_MS = 300_000  # a cold compile on a loaded machine takes minutes
SHOTS = {
    "explorer.png": "",  # the paper's design, dimensionless mode
    "explorer_physical.png": "?mode=physical",  # the paper's car, in SI units
}
"""Image name -> the query string of the page it shows."""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(log):
    port = _free_port()
    env = {**os.environ, "TF_CPP_MIN_LOG_LEVEL": "3", "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "jaxsusp.views.explorer", "--port", str(port), "--no-browser"]
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=ROOT)
    url, t0 = f"http://localhost:{port}/", time.perf_counter()
    while True:
        try:
            urllib.request.urlopen(url, timeout=5).read()
            return proc, url
        except OSError:
            if proc.poll() is not None or time.perf_counter() - t0 > WAIT_MS / 1e3:
                proc.kill()
                raise SystemExit(f"the explorer did not start; its log: {log.name}") from None
            time.sleep(0.2)


def shoot(page, url: str, path: Path) -> None:
    """Open ``url``, wait until the page is complete, save its screenshot at ``path``."""
    from playwright.sync_api import expect

    page.goto(url, timeout=WAIT_MS)
    page.wait_for_selector("[data-q=U]", timeout=WAIT_MS)
    expect(page.get_by_text("computing the line")).to_have_count(0, timeout=WAIT_MS)
    page.mouse.move(5, 995)  # no slider tooltip over the labels
    page.wait_for_timeout(500)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    page.screenshot(path=str(tmp), type="png")
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "gallery", help="folder")
    ap.add_argument("--only", nargs="*", choices=sorted(SHOTS), help="these images only")
    ap.add_argument("--overwrite", action="store_true", help="replace existing images")
    ap.add_argument("--chromium", default=CHROMIUM, help="the Chromium executable")
    args = ap.parse_args(argv)
    names = args.only or list(SHOTS)
    exist = [args.out / n for n in names if (args.out / n).exists()]
    if exist and not args.overwrite:
        print(
            f"{', '.join(map(str, exist))} exist: pass --overwrite to replace them", file=sys.stderr
        )
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    from playwright.sync_api import sync_playwright

    with tempfile.NamedTemporaryFile("w", suffix=".log", delete=False) as log:
        proc, url = _serve(log)
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(
                    executable_path=args.chromium, args=["--headless", "--no-sandbox"]
                )
                page = browser.new_page(viewport=VIEWPORT)
                for name in names:
                    shoot(page, url + SHOTS[name], args.out / name)
                    print(args.out / name)
                browser.close()
        finally:
            proc.terminate()
            proc.wait(15)
    os.unlink(log.name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
