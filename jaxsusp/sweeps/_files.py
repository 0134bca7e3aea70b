"""What is at an output path: `load_sweep` reads a sweep file or store, and an existing
output is refused with what it holds and how to proceed."""

from __future__ import annotations

from pathlib import Path

from ._zarr import is_complete, load_zarr, read_layout
from .store import _Grid, _load_npz


def load_sweep(path) -> _Grid:
    """Read a sweep written by `run_spec` or `SweepResult.save`: an ``.npz`` file or a ``.zarr`` store.

    No pickle is ever loaded. A ``.zarr`` store is read whole into memory (open
    it with `xarray.open_zarr` to read it lazily).

    Parameters
    ----------
    path : str or os.PathLike
        The ``.npz`` file or ``.zarr`` directory.

    Returns
    -------
    SweepResult or ResponseSweepResult

    Raises
    ------
    ValueError
        If it is not a jaxsusp sweep (not an archive, truncated, foreign arrays, a
        store of another format) or an unfinished ``.zarr`` store.
    OSError
        If it cannot be read.

    Examples
    --------
    >>> import os, tempfile
    >>> from jaxsusp.sweeps import load_sweep, sweep
    >>> r = sweep({"eps4": [0.5, 1.0]}, {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2},
    ...           progress=False)
    >>> p = r.save(os.path.join(tempfile.mkdtemp(), "s.npz"))
    >>> load_sweep(p).U.shape
    (2,)
    """
    path = Path(path)
    if path.is_dir():
        return load_zarr(path)
    return _load_npz(path)


def _what_is(out: Path, digest: str) -> tuple[str, bool]:
    """(what the existing output ``out`` holds, whether it belongs to the spec of ``digest``)."""
    if out.is_dir():
        try:
            layout = read_layout(out)
        except ValueError:
            return "not a jaxsusp sweep store", False
        if layout["spec_digest"] != digest:
            return "a sweep store of another spec", False
        state = "finished" if is_complete(out) else "unfinished"
        return f"this spec's {state} store", True
    try:
        done = _load_npz(out)
    except ValueError:
        return "not a jaxsusp sweep file", False
    except OSError as err:
        return f"unreadable: {err.strerror}", False
    if done.metadata.get("spec_digest") != digest:
        return "a jaxsusp sweep of another spec", False
    return "this spec's finished result", True


def existing_output(out: Path, digest: str, partial: Path | None = None) -> ValueError:
    """The refusal of an existing output: what it is, and how to proceed."""
    what, same = _what_is(out, digest)
    how = "pass --overwrite (overwrite=True) to replace it once the new result is complete"
    if partial is not None and partial.exists():
        how = (
            f"an interrupted --overwrite run left {partial}: pass --resume --overwrite to finish "
            f"it, or --overwrite to start over"
        )
    elif same:
        how += ", or --resume (resume=True) to " + (
            "keep it" if "finished" in what else "continue it"
        )
    return ValueError(f"output {out} exists ({what}); nothing was written: {how}")
