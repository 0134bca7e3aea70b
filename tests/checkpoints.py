"""Test helper: the ``.npz`` checkpoint that an interrupted `run_spec` leaves behind."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from jaxsusp.sweeps import SweepInterrupted, run_spec


def interrupted_checkpoint(spec, out, chunk_size=None) -> Path:
    """Run ``spec`` to ``out`` (an ``.npz``), interrupted as it saves its first chunk.

    Returns ``OUT.npz.ckpt``: the checkpoint of ``spec`` and ``chunk_size`` with its
    manifest and no chunk, as a Ctrl-C during the first chunk leaves it.
    """

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    with pytest.MonkeyPatch.context() as m:
        m.setattr(np, "save", interrupt)  # the chunk writer's numpy call
        with pytest.raises(SweepInterrupted):
            run_spec(spec, out, chunk_size=chunk_size, progress=False)
    ckpt = Path(str(out) + ".ckpt")
    assert (ckpt / "manifest.json").is_file() and not list(ckpt.glob("chunk_*"))
    return ckpt
