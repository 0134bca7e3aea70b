"""Files on disk: atomic writes, and what an output path may be (the bottom layer of sweeps).

Every file is written atomically (a temporary file in the same directory,
fsync, then `os.replace`), so a reader, or a run resumed after a kill, never
sees half a file.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write(path: Path, write) -> None:
    """Write via a temporary file in the same directory, fsync, then `os.replace` onto ``path``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


OUTPUT_SUFFIXES = {
    ".npz": "one file, written whole at the end",
    ".zarr": "a Zarr store, written chunk by chunk",
}
"""The output formats of a sweep, by suffix."""


def output_kind(out: Path) -> str:
    """``"npz"`` or ``"zarr"``: the format an output path names by its suffix.

    Raises
    ------
    ValueError
        If the suffix is not one of `OUTPUT_SUFFIXES`, naming the accepted ones.
    """
    suffix = Path(out).suffix
    if suffix not in OUTPUT_SUFFIXES:
        accepted = "; ".join(f"{k} ({v})" for k, v in OUTPUT_SUFFIXES.items())
        raise ValueError(
            f"output {out}: suffix {suffix or '(none)'!r} is not a sweep format; accepted: {accepted}"
        )
    return suffix[1:]


def check_not_dangling(out: Path) -> None:
    """Refuse an output path that is a symbolic link to nothing: writing there would
    replace the link, which is not what its owner left it for.

    Raises
    ------
    ValueError
        If ``out`` is a symbolic link whose target does not exist.
    """
    if out.is_symlink() and not out.exists():
        raise ValueError(
            f"output {out} is a symbolic link to {os.readlink(out)}, which does not exist; "
            f"nothing was written: remove the link, or give the path it points to"
        )


def check_output(out: Path, store: bool) -> None:
    """Refuse, before any work, an output path that cannot be written.

    Raises
    ------
    ValueError
        If the parent directory is missing or not writable, if an ``.npz`` output
        is an existing directory, or a ``.zarr`` one an existing file, or if the
        output is a symbolic link to nothing.
    """
    check_not_dangling(out)
    parent = out.parent
    if not parent.is_dir():
        raise ValueError(f"output directory {parent} does not exist (create it first)")
    try:
        fd, probe = tempfile.mkstemp(dir=parent, prefix=f".{out.name}.", suffix=".probe")
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise ValueError(f"output directory {parent} is not writable ({err.strerror})") from None
    if not store and out.is_dir():
        raise ValueError(f"output {out} is an existing directory; give a file name (OUT.npz)")
    if store and out.exists() and not out.is_dir():
        raise ValueError(f"output {out} is an existing file, not a .zarr store")
    if out.exists() and not os.access(out, os.W_OK):
        raise ValueError(f"output {out} exists and is not writable")
