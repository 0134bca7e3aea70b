"""Write the figure set to a directory, with an ``index.md`` that lists it."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from tqdm.auto import tqdm

from ._studies import Studies
from .table import FIGURES


def figure_names() -> list[str]:
    """The file names `make_figures` writes, in order.

    Returns
    -------
    list of str
        ``figNN_<what>.png`` names, one per entry of `FIGURES`.

    Examples
    --------
    >>> figure_names()[0]
    'fig01_linear_frequency_response.png'
    """
    return [f.name for f in FIGURES]


def make_figures(
    out_dir,
    *,
    quick: bool = False,
    only=None,
    progress: bool = True,
    dpi: int = 110,
    overwrite: bool = False,
) -> list[Path]:
    """Compute and write every figure of the paper that the model can make, and ``index.md``.

    Each figure computes what it draws (linear model, sweeps, lines of minima,
    Pareto fronts, alternatives, the ride-and-handling optimum, nonlinear
    frequency responses); results shared by several figures are computed once.

    Parameters
    ----------
    out_dir : str or path
        Output directory (created if missing).
    quick : bool
        Coarser grids and fewer nonlinear frequencies (for tests).
    only : iterable of str, optional
        Name prefixes, e.g. ``["fig01", "fig12"]``: only those figures.
    progress : bool
        Show a tqdm bar over the figures (once the work has run 2 s).
    dpi : int
        Resolution of the PNG files, dots per inch.
    overwrite : bool
        Replace figures (and ``index.md``) that exist in ``out_dir``.

    Returns
    -------
    list of pathlib.Path
        The PNG files written, then ``index.md``. They are drawn into a temporary
        folder inside ``out_dir`` and moved into place (`os.replace`) only once
        the whole set is drawn, so an interrupted run changes no file.

    Raises
    ------
    ValueError
        Before any work, if a file to be written exists and ``overwrite`` is false
        (naming it), or ``out_dir`` is an existing file.

    Examples
    --------
    >>> import tempfile
    >>> paths = make_figures(tempfile.mkdtemp(), only=["fig01"], progress=False)
    >>> [p.name for p in paths]
    ['fig01_linear_frequency_response.png', 'index.md']
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir {out} is an existing file; give a directory")
    specs = [f for f in FIGURES if not only or any(f.name.startswith(p) for p in only)]
    names = [*(f.name for f in specs), "index.md"]
    existing = [n for n in names if (out / n).exists()]
    if existing and not overwrite:
        shown = ", ".join(existing[:3]) + (f" and {len(existing) - 3} more" if existing[3:] else "")
        raise ValueError(
            f"{out} already holds {shown}; nothing was written: pass --overwrite "
            f"(overwrite=True) to replace them once the new set is drawn, or choose another --out"
        )
    out.mkdir(parents=True, exist_ok=True)
    studies = Studies(quick)
    lines = []
    with tempfile.TemporaryDirectory(dir=out, prefix=".figures-") as tmp:
        for spec in tqdm(specs, desc="figures", disable=not progress, delay=2.0):
            t0 = time.perf_counter()
            spec.draw(studies).savefig(Path(tmp) / spec.name, dpi=dpi)
            lines.append(
                f"- [{spec.name}]({spec.name}): {spec.what} ({time.perf_counter() - t0:.1f} s)"
            )
        text = "# jaxsusp: the paper's figures, recomputed\n\n" + "\n".join(lines) + "\n"
        (Path(tmp) / "index.md").write_text(text)
        for name in names:
            os.replace(Path(tmp) / name, out / name)
    return [out / n for n in names]
