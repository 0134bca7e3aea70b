"""The explorer's one compiled program (a design's curves, criteria and poles).

A redraw runs one XLA program. `start` traces, lowers and compiles it in a
background thread, so that the web server starts meanwhile; JAX's persistent
compilation cache (`jaxsusp.enable_compilation_cache`, which ``jaxsusp explore``
turns on) keeps the compiled code between runs, so a later start traces and
lowers it and loads the code instead of compiling it.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import platform
import sys
import threading
from concurrent.futures import Future
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..._jit import LazyJit
from ...criteria import rms
from ...model import Design, natural_frequencies, step_response, transmissibility

R = np.geomspace(0.05, 20.0, 400)
"""Frequency ratios r = omega / omega_s (–) of the frequency plot."""
T = np.linspace(0.0, 30.0, 400)
"""Dimensionless times omega_s t (–) of the step plot."""
OUTPUTS = ("mu", "u", "tau", "eta", "z_s", "holding_force", "U", "Phi", "gamma", "poles")
"""What the program returns, in order (docs/model.md §4-§6)."""
_PACKAGE = Path(__file__).resolve().parents[2]  # jaxsusp/
_LOCK = threading.Lock()
_FUTURE: Future | None = None


def curves_and_numbers(eps1, eps2, eps3, eps4):
    """A design's transmissibilities on `R`, step response on `T`, RMS criteria and poles.

    One program for everything a redraw needs: it compiles in about 60 % of the time of
    the four separate programs. Returns the arrays named by `OUTPUTS`.
    """
    d = Design(eps1, eps2, eps3, eps4)
    tr, st, c = transmissibility(d, R), step_response(d, T), rms(d)
    return (tr.mu, tr.u, tr.tau, tr.eta, st.z_s, st.holding_force, c.U, c.Phi, c.gamma) + (
        natural_frequencies(d),
    )


def _version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return ""


@functools.cache
def digest() -> str:
    """The key of the explorer's stored reference curves: every jaxsusp source file, the
    versions of Python, jax and jaxlib, and the machine.

    Examples
    --------
    >>> len(digest())
    32
    """
    h = hashlib.sha256()
    for part in (
        jax.__version__,
        _version("jaxlib"),
        sys.version,
        str(jax.config.jax_enable_x64),
        jax.default_backend(),
        platform.machine(),
    ):
        h.update(part.encode() + b"\0")
    for path in sorted(_PACKAGE.rglob("*.py")):
        h.update(str(path.relative_to(_PACKAGE)).encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:32]


def store_dir(cache_dir=None) -> Path | None:
    """The explorer's folder in ``cache_dir`` (default: JAX's compilation cache, if set)."""
    if cache_dir is None:
        cache_dir = jax.config.jax_compilation_cache_dir
    return None if not cache_dir else Path(cache_dir) / "explorer"


def _compile():
    """`curves_and_numbers` of four float64 scalars, compiled (or loaded from JAX's cache)."""

    def jaxsusp_explorer(eps1, eps2, eps3, eps4):
        return curves_and_numbers(eps1, eps2, eps3, eps4)

    s = jax.ShapeDtypeStruct((), jnp.float64)
    # One design's work runs in under a millisecond: compile time is what counts.
    return LazyJit(jaxsusp_explorer, quick=True).lower(s, s, s, s).compile()


def start() -> Future:
    """Start compiling the program in a background thread; once per process.

    The program comes from JAX's persistent compilation cache when it holds it
    (see `jaxsusp.enable_compilation_cache`).

    Returns
    -------
    concurrent.futures.Future
        Of the compiled program, a function of eps1..eps4 returning `OUTPUTS`.

    Examples
    --------
    >>> start() is start()
    True
    """
    global _FUTURE
    with _LOCK:
        if _FUTURE is not None:
            return _FUTURE
        _FUTURE = fut = Future()

    def work():
        try:
            fut.set_result(_compile())
        except Exception as err:  # noqa: BLE001 - raised again by `program`
            fut.set_exception(err)

    threading.Thread(target=work, name="jaxsusp-explorer-compile", daemon=True).start()
    return fut


def ready() -> bool:
    """Whether the program is compiled (or failed to), so that `program` will not wait."""
    return start().done()


def program():
    """The compiled program (waits for `start`'s compilation if needed)."""
    return start().result()
