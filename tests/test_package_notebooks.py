"""Every notebook runs top to bottom (nbclient), shows its plots, is stored without outputs,
and uses the library."""

import json
import re
import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


def test_there_is_a_notebook_per_study():
    names = [p.stem for p in NOTEBOOKS]
    assert len(names) >= 6, names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_stored_without_outputs(path):
    book = json.loads(path.read_text())
    for cell in book["cells"]:
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and cell["execution_count"] is None, path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_names_no_file_outside_the_repository(path):
    text = path.read_text()
    outside = ("MODEL" + ".md", "../" + "shared")  # spelled apart: this file names neither
    assert not any(name in text for name in outside), path.name


def _outputs(cell, kind):
    return [o for o in cell.outputs if o.output_type == kind]


@pytest.mark.slow
@pytest.mark.alone  # a kernel of its own per notebook: one xdist work unit each
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_and_shows_its_plots(path, tmp_path):
    book = nbformat.read(path, as_version=4)
    client = NotebookClient(
        book, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    t0 = time.perf_counter()
    client.execute()
    elapsed = time.perf_counter() - t0
    code = [c for c in book.cells if c.cell_type == "code"]
    assert not [o for c in code for o in _outputs(c, "error")]
    for cell in code:
        shown = [o for o in cell.outputs if o.output_type in ("display_data", "execute_result")]
        text = " ".join(o.data.get("text/plain", "") for o in shown)
        assert not re.search(r"<Figure size", text) or any("image/png" in o.data for o in shown)
        if "plots." in cell.source:
            assert any("image/png" in o.data for o in shown), cell.source[:80]
        stderr = "".join(o.text for o in _outputs(cell, "stream") if o.name == "stderr")
        assert "likely stuck" not in stderr, stderr[:300]
    print(f"{path.name}: {elapsed:.1f} s")
