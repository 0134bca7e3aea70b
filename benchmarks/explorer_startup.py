"""Benchmark: ``jaxsusp explore`` start-up, from process start to a page showing the numbers.

Launches ``python -m jaxsusp.cli explore --no-browser --port P`` (what the ``jaxsusp
explore`` console script runs, without the pyenv shim) as a subprocess and, in the
system Chromium driven by Playwright (launched beforehand, so not in the time), loads
``http://localhost:P/`` as soon as the server answers and waits until the page shows
``U = `` with a number. For each run it prints:

- ``http``: seconds from process start until the server answered the page request;
- ``numbers``: seconds from process start until ``U = <number>`` is in the page (the
  issue 16 target: <= 10 s);
- ``server CPU``: CPU seconds the server process had used by then (less sensitive to
  other load than the wall time);
- ``move``: seconds from a click on the eps2 slider, right after, to new numbers
  (the app is usable, not only shown; the redraw target is < 0.3 s once warm).

After each run the server is left until it is idle (a user's session lasts long enough
for it to store its references), then stopped. Each version gets a fresh
compilation cache (``JAXSUSP_CACHE_DIR`` = a new temporary
directory): its first run starts from the empty cache and fills it, the ``--repeat``
runs after it load it (``warm``). ``--baseline DIR`` times another copy of the
package (DIR holds its ``jaxsusp/``, e.g. ``git archive HEAD jaxsusp | tar -x -C
DIR``) in the same run, interleaved with this tree's runs.

Run: python benchmarks/explorer_startup.py [--repeat 2] [--baseline DIR] [--no-empty]
"""

import argparse
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CHROMIUM = "/usr/bin/chromium"  # as tests/test_views_explorer_browser.py
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
LIMIT_S = 300.0


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _number(page, q):
    """The number shown in ``[data-q=q]`` (Playwright locators pierce the shadow roots), or None."""
    try:
        return float(page.locator(f"[data-q={q}]").first.inner_text(timeout=2000))
    except Exception:  # not there yet, or not a number yet
        return None


def _cpu_s(pid):
    """User + system CPU seconds of process ``pid`` so far (Linux), NaN elsewhere."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return float("nan")


def _settle(pid, limit_s=180.0):
    """Wait until the server is idle (as a user's session would let it store its program)."""
    t0, last = time.perf_counter(), _cpu_s(pid)
    while time.perf_counter() - t0 < limit_s:
        time.sleep(2.0)
        now = _cpu_s(pid)
        if now - last < 0.1:
            return
        last = now


def _wait(cond, what, t0):
    while (value := cond()) is None:
        if time.perf_counter() - t0 > LIMIT_S:
            raise RuntimeError(f"no {what} after {LIMIT_S:.0f} s")
        time.sleep(0.01)
    return value


def one_run(browser, pythonpath, cache_dir):
    """(http s, numbers s, first move s, server CPU s at numbers) of one fresh server process."""
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("JAX_COMPILATION_CACHE")}
    env.update(PYTHONPATH=pythonpath, JAXSUSP_CACHE_DIR=cache_dir, TF_CPP_MIN_LOG_LEVEL="3")
    cmd = [sys.executable, "-m", "jaxsusp.cli", "explore", "--no-browser", "--port", str(port)]
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    log = tempfile.NamedTemporaryFile(prefix="explorer-server-", suffix=".log")
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, env=env, stdout=log, stderr=subprocess.STDOUT, cwd=tempfile.gettempdir()
    )
    try:

        def answered():
            if proc.poll() is not None:
                with open(log.name, errors="replace") as f:
                    raise RuntimeError(f"server exited {proc.returncode}: {f.read()[-2000:]}")
            # Connect first: a page.goto refused by a port not yet listening leaves a
            # navigation to Chromium's error page that interrupts every later goto.
            try:
                socket.create_connection(("localhost", port), timeout=1.0).close()
            except OSError:  # connection refused: not listening yet
                return None
            page.goto(f"http://localhost:{port}/", timeout=LIMIT_S * 1e3)
            return time.perf_counter() - t0

        http = _wait(answered, "answer", t0)
        u = _wait(lambda: _number(page, "U"), "numbers", t0)
        numbers, cpu = time.perf_counter() - t0, _cpu_s(proc.pid)
        track = page.locator(".noUi-base").nth(2)  # log10(eps2 - 1)
        box = track.bounding_box()
        t1 = time.perf_counter()
        track.click(position={"x": box["width"] * 0.3, "y": box["height"] / 2})
        _wait(lambda: (v := _number(page, "U")) is not None and v != u or None, "move", t1)
        move = time.perf_counter() - t1
        _settle(proc.pid)
        return http, numbers, move, cpu
    finally:
        page.close()
        proc.terminate()
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="warm-cache runs per version")
    ap.add_argument("--baseline", metavar="DIR", help="another copy's parent directory")
    ap.add_argument("--tree", metavar="DIR", default=ROOT, help="the copy timed as 'this tree'")
    ap.add_argument("--no-empty", action="store_true", help="skip reporting the empty-cache run")
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    versions = [("this tree", args.tree)] + ([("baseline", args.baseline)] if args.baseline else [])
    caches = {name: tempfile.mkdtemp(prefix="jaxsusp-explorer-cache-") for name, _ in versions}
    runs = {(name, kind): [] for name, _ in versions for kind in ("empty", "warm")}
    print(f"uptime: {os.getloadavg()} load on {os.cpu_count()} CPUs")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            for i in range(1 + args.repeat):
                kind = "empty" if i == 0 else "warm"
                for name, path in versions:
                    r = one_run(browser, path, caches[name])
                    runs[name, kind].append(r)
                    print(
                        f"{name:9s} {kind:5s} cache: http {r[0]:5.1f} s, numbers {r[1]:5.1f} s, "
                        f"first move {1e3 * r[2]:5.0f} ms; server CPU {r[3]:5.1f} s by the numbers "
                        f"(load {os.getloadavg()[0]:.2f})",
                        flush=True,
                    )
            browser.close()
    finally:
        for c in caches.values():
            shutil.rmtree(c, ignore_errors=True)
    print("\nmedian seconds from process start to numbers in the page:")
    for kind in ("empty", "warm") if not args.no_empty else ("warm",):
        med = {
            n: statistics.median(r[1] for r in runs[n, kind]) for n, _ in versions if runs[n, kind]
        }
        line = ", ".join(f"{n} {t:.1f} s" for n, t in med.items())
        if "baseline" in med:
            line += f"; ratio {med['this tree'] / med['baseline']:.2f}"
        print(f"  {kind:5s} cache: {line}")
    print(f"uptime: {os.getloadavg()}")


if __name__ == "__main__":
    main()
