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


FORMATS = ("png", "svg", "pdf")
"""The file formats `make_figures` writes."""
DEFAULT_DPI = 300
"""Resolution of PNG figures unless told otherwise, dots per inch."""


def make_figures(
    out_dir,
    *,
    quick: bool = False,
    only=None,
    progress: bool = True,
    dpi: int = DEFAULT_DPI,
    format: str = "png",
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
        Resolution, dots per inch (default 300): the pixel size of a PNG, and of the
        images embedded in an SVG or PDF; in [10, 2400].
    format : {"png", "svg", "pdf"}
        File format; the names end in ``.png``, ``.svg`` or ``.pdf``.
    overwrite : bool
        Replace figures (and ``index.md``) that exist in ``out_dir``.

    Returns
    -------
    list of pathlib.Path
        The figure files written, then ``index.md``. They are drawn into a temporary
        folder inside ``out_dir`` and moved into place (`os.replace`) only once
        the whole set is drawn, so an interrupted run changes no file.

    Raises
    ------
    ValueError
        Before any work, if a file to be written exists and ``overwrite`` is false
        (naming it), or ``out_dir`` is an existing file; for a prefix of ``only`` that
        names no figure; for a format not in
        `FORMATS` or a dpi outside [10, 2400].

    Examples
    --------
    >>> import tempfile
    >>> paths = make_figures(tempfile.mkdtemp(), only=["fig01"], progress=False, format="svg")
    >>> [p.name for p in paths]
    ['fig01_linear_frequency_response.svg', 'index.md']
    """
    if format not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}; got {format!r}")
    if not (isinstance(dpi, int | float) and 10 <= dpi <= 2400):
        raise ValueError(f"dpi must be a number of dots per inch in [10, 2400]; got {dpi!r}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir {out} is an existing file; give a directory")
    only = [only] if isinstance(only, str) else only
    unknown = [p for p in only or () if not any(f.name.startswith(p) for f in FIGURES)]
    if unknown:
        raise ValueError(
            f"only: no figure's name starts with {', '.join(map(repr, unknown))}; the figures "
            f"are {', '.join(Path(f.name).stem for f in FIGURES)}"
        )
    specs = [f for f in FIGURES if not only or any(f.name.startswith(p) for p in only)]
    names = [Path(f.name).with_suffix("." + format).name for f in specs]
    existing = [n for n in [*names, "index.md"] if (out / n).exists()]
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
        for spec, name in tqdm(
            list(zip(specs, names)), desc="figures", disable=not progress, delay=2.0
        ):
            t0 = time.perf_counter()
            spec.draw(studies).savefig(Path(tmp) / name, dpi=dpi, format=format)
            lines.append(f"- [{name}]({name}): {spec.what} ({time.perf_counter() - t0:.1f} s)")
        text = "# jaxsusp: the paper's figures, recomputed\n\n" + "\n".join(lines) + "\n"
        (Path(tmp) / "index.md").write_text(text)
        for name in [*names, "index.md"]:
            os.replace(Path(tmp) / name, out / name)
    return [out / n for n in [*names, "index.md"]]
