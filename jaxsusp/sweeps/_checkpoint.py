"""Checkpoints of ``.npz`` runs: ``OUT.npz.ckpt/`` with a manifest and one file per chunk.

``manifest.json`` records the spec digest (axis values, fixed values, options),
the chunk size and the grid; ``chunk_NNNNNNNN.npy`` holds a finished chunk's
outputs, shape ``(len(outputs), n)``, written atomically. A checkpoint of
another spec or chunk size, or one that is corrupt, is refused with a message
that says what to do.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np

from ._io import atomic_write
from .spec import FORMAT, SweepSpec

_CHUNK_RE = re.compile(r"^chunk_(\d{8})\.npy$")
_TMP_RE = re.compile(r"^\.(chunk_\d{8}\.npy|manifest\.json)\..*\.tmp$")  # atomic_write's
_MANIFEST_KEYS = ("format", "spec_digest", "chunk_size", "n_designs", "n_chunks")


def check_chunk_size(chunk_size, default: int) -> int:
    """``chunk_size`` as an int >= 1, or ``default`` for None; ValueError otherwise."""
    if chunk_size is None:
        return default
    if (
        isinstance(chunk_size, bool)
        or not isinstance(chunk_size, int | np.integer)
        or chunk_size < 1
    ):
        raise ValueError(f"chunk_size must be an integer >= 1 (or None); got {chunk_size!r}")
    return int(chunk_size)


def n_chunks(spec: SweepSpec, chunk_size: int) -> int:
    """Chunks of ``chunk_size`` designs in the flat (C-order) grid; at least one."""
    return max(1, -(-spec.size // chunk_size))


def _corrupt(ckpt: Path, why: str) -> ValueError:
    return ValueError(
        f"checkpoint {ckpt} is corrupt or not a jaxsusp checkpoint ({why}); delete it to start over"
    )


def _read_manifest(ckpt: Path) -> dict:
    try:
        manifest = json.loads((ckpt / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise _corrupt(ckpt, f"unreadable manifest.json: {type(err).__name__}") from None
    if not isinstance(manifest, dict) or any(k not in manifest for k in _MANIFEST_KEYS):
        raise _corrupt(ckpt, "manifest.json lacks the keys of a jaxsusp sweep")
    return manifest


def _check_manifest(ckpt: Path, manifest: dict, spec: SweepSpec, chunk_size, default) -> int:
    if manifest["spec_digest"] != spec.digest or manifest["format"] != FORMAT:
        raise ValueError(
            f"checkpoint {ckpt} was made by a different spec (digest "
            f"{str(manifest['spec_digest'])[:12]}..., this spec {spec.digest[:12]}...; the "
            f"digest covers axis values, fixed values and options such as r_range); "
            f"refusing to mix it in: delete it or choose another output path"
        )
    outputs = manifest.get("outputs", list(spec.outputs))
    if not isinstance(outputs, list):
        raise _corrupt(ckpt, f"outputs {outputs!r}")
    if outputs != list(spec.outputs):
        raise ValueError(
            f"checkpoint {ckpt} holds the outputs {', '.join(map(str, outputs))}, this version "
            f"writes {', '.join(spec.outputs)}: it was started by another jaxsusp version; "
            f"finish it with that version, or pass --overwrite (overwrite=True) to start over"
        )
    saved = manifest["chunk_size"]
    if isinstance(saved, bool) or not isinstance(saved, int) or saved < 1:
        raise _corrupt(ckpt, f"chunk_size {saved!r}")
    if chunk_size is not None and check_chunk_size(chunk_size, default) != saved:
        raise ValueError(
            f"chunk_size={chunk_size} differs from the checkpoint's {saved} ({ckpt}); "
            f"resume with the same chunk size, or omit it"
        )
    return saved


def open_checkpoint(ckpt: Path, spec: SweepSpec, chunk_size, resume: bool, default: int) -> int:
    """Create or validate the checkpoint directory; return the chunk size to use.

    Raises
    ------
    ValueError
        If it exists and ``resume`` is false; if it belongs to another spec or
        chunk size; if it is corrupt or not a jaxsusp checkpoint.
    """
    if ckpt.exists():
        if not resume:
            raise ValueError(
                f"checkpoint {ckpt} exists from an interrupted run: pass --resume "
                f"(resume=True) to continue it, or --overwrite (overwrite=True) to start over"
            )
        if not ckpt.is_dir():
            raise _corrupt(ckpt, "not a directory")
        if (ckpt / "manifest.json").exists():
            return _check_manifest(ckpt, _read_manifest(ckpt), spec, chunk_size, default)
        if any(_CHUNK_RE.match(p.name) for p in ckpt.iterdir()):
            raise _corrupt(ckpt, "chunks but no manifest.json")
    chunk_size = check_chunk_size(chunk_size, default)
    ckpt.mkdir(parents=False, exist_ok=True)
    manifest = {
        "format": FORMAT,
        "spec_digest": spec.digest,
        "chunk_size": chunk_size,
        "n_designs": spec.size,
        "n_chunks": n_chunks(spec, chunk_size),
        "shape": list(spec.shape),
        "axes": list(spec.names),
        "outputs": list(spec.outputs),
    }
    text = json.dumps(manifest, indent=1).encode()
    atomic_write(ckpt / "manifest.json", lambda f: f.write(text))
    return chunk_size


def discard_checkpoint(ckpt: Path) -> None:
    """Remove a jaxsusp checkpoint (only one: ValueError, and nothing removed, for anything else)."""
    if not ckpt.is_dir():
        raise _corrupt(ckpt, "not a directory")
    if (ckpt / "manifest.json").exists():
        _read_manifest(ckpt)
    if any(
        not (_CHUNK_RE.match(p.name) or p.name == "manifest.json" or _TMP_RE.match(p.name))
        for p in ckpt.iterdir()
    ):
        raise _corrupt(ckpt, "it holds files other than chunks and manifest.json")
    shutil.rmtree(ckpt)


def chunk_path(ckpt: Path, k: int) -> Path:
    """The file of chunk ``k``."""
    return ckpt / f"chunk_{k:08d}.npy"


def read_chunk(ckpt: Path, k: int, shape: tuple[int, int]) -> np.ndarray | None:
    """Chunk ``k`` if finished, else None; ValueError if the file is not such a chunk."""
    path = chunk_path(ckpt, k)
    if not path.exists():
        return None
    try:
        v = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as err:
        raise _corrupt(ckpt, f"{path.name} is unreadable: {type(err).__name__}") from None
    if not isinstance(v, np.ndarray) or v.shape != shape or v.dtype != np.float64:
        raise _corrupt(ckpt, f"{path.name} has shape {getattr(v, 'shape', '?')}, expected {shape}")
    return v


def write_chunk(ckpt: Path, k: int, values: np.ndarray) -> None:
    """Save chunk ``k`` atomically."""
    v = np.ascontiguousarray(values, dtype=np.float64)
    atomic_write(chunk_path(ckpt, k), lambda f: np.save(f, v))
