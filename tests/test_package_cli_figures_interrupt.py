"""`jaxsusp figures` stops cleanly too (issue 27): SIGINT or SIGTERM while the figures are
drawn prints one line (nothing changed, and the command to rerun), no traceback, and every
file in the folder keeps its bytes; a prefix of ``--only`` that names no figure is refused
before any work."""

import hashlib
import os
import shlex
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from jaxsusp import cli

ROOT = Path(__file__).resolve().parents[1]

# A run of `jaxsusp figures` whose second figure draws for a long time: the signal arrives
# while it is drawing, after the first figure is drawn (into the temporary folder).
DRIVER = textwrap.dedent(
    """
    import sys, time
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from jaxsusp import cli
    from jaxsusp.views.figures import make as make_mod

    class Fig:
        def __init__(self, name, slow):
            self.name, self.what, self.slow = name, "a test figure", slow

        def draw(self, studies):
            if self.slow:
                print("drawing", flush=True)
                while True:
                    time.sleep(0.01)
            fig, ax = plt.subplots()
            ax.plot([0, 1], [0, 1])
            return fig

    make_mod.FIGURES = [Fig("fig01_a.png", False), Fig("fig02_b.png", True)]
    sys.exit(cli.main(sys.argv[1:]))
    """
)


def _tree(path: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(path.iterdir())}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_drawing_prints_one_line_and_changes_no_file(tmp_path, sig):
    out = tmp_path / "figs"
    out.mkdir()
    (out / "fig01_a.png").write_bytes(b"an old figure")
    (out / "mine.txt").write_text("not a figure")
    before = _tree(out)
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    args = ["figures", "--out", str(out), "--overwrite", "--no-progress"]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONWARNINGS": "ignore"}
    proc = subprocess.Popen(
        [sys.executable, str(driver), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        env=env,
    )
    try:
        assert proc.stdout.readline().strip() == b"drawing", proc.communicate()
        time.sleep(0.2)
        os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    err = err.decode()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    name = signal.Signals(sig).name
    assert err.startswith(f"jaxsusp figures: interrupted ({name}): no file in {out}"), err
    assert shlex.split(err.split("rerun with: ")[1]) == ["jaxsusp", *args]
    assert _tree(out) == before  # the drawn figure was discarded with the temporary folder
    assert sorted(os.listdir(out)) == ["fig01_a.png", "mine.txt"]


def test_an_only_prefix_that_names_no_figure_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "figs"
    assert cli.main(["figures", "--out", str(out), "--only", "fig01", "fig99"]) == 2
    err = capsys.readouterr().err
    assert "'fig99'" in err and "fig01_linear_frequency_response" in err, err
    assert "'fig01'" not in err
    assert not out.exists()
