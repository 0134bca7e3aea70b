"""The explorer's one compiled program (a design's curves, criteria and poles), kept on disk.

A redraw runs one XLA program. Tracing and lowering it costs about 2 s of Python even
when XLA's compilation cache holds the compiled code, so the compiled executable itself
is stored (``jax.experimental.serialize_executable``) beside that cache, under a key
that changes with every source file of jaxsusp, the jax and jaxlib versions, the
Python version, the XLA flags and the CPU: a later start loads it in about 0.1 s. When
the key has no stored program, the program is lowered in the calling thread and
compiled in a background thread (XLA releases the GIL while it compiles), so that
the web server starts meanwhile.

The program's name carries the key: an executable that XLA's own cache hands back
cannot be serialized again (its functions are missing when it is loaded), so each key
compiles afresh once. Each stored program is checked when written (it must give the
compiled program's numbers bit for bit, here and in a fresh child process, which
catches a kernel that a fresh process lacks) and when read (it must run); one that
fails is not used.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pickle
import platform
import subprocess
import sys
import threading
from concurrent.futures import Future
from pathlib import Path

import jax
import jax.numpy as jnp
import jaxlib
import numpy as np

from ..._jit import CPU_QUICK_COMPILE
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


def _cpu() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            return next((line for line in f if line.startswith("flags")), "")
    except OSError:
        return platform.processor()


@functools.cache
def digest() -> str:
    """The key of the stored program: every jaxsusp source file, the versions and the CPU.

    Examples
    --------
    >>> len(digest())
    32
    """
    h = hashlib.sha256()
    for part in (
        jax.__version__,
        jaxlib.__version__,
        sys.version,
        str(jax.config.jax_enable_x64),
        os.environ.get("XLA_FLAGS", ""),
        jax.default_backend(),
        platform.machine(),
        _cpu(),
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


def _stored(cache_dir, key: str) -> Path | None:
    folder = store_dir(cache_dir)
    return None if folder is None else folder / f"snapshot-{key}.pkl"


_CHECK = (0.15, 5.18, 0.2, 1.8)  # a design every stored program is run on


def _lower(tag: str):
    """`curves_and_numbers` of four float64 scalars, lowered, as the XLA program ``tag``."""

    def program(eps1, eps2, eps3, eps4):
        return curves_and_numbers(eps1, eps2, eps3, eps4)

    program.__name__ = program.__qualname__ = f"jaxsusp_explorer_{tag}"
    s = jax.ShapeDtypeStruct((), jnp.float64)
    # One design's work runs in under a millisecond: compile time is what counts.
    opts = CPU_QUICK_COMPILE if jax.default_backend() == "cpu" else None
    return jax.jit(program, compiler_options=opts).lower(s, s, s, s)


def _run(program) -> list[np.ndarray]:
    return [np.asarray(x) for x in program(*map(np.float64, _CHECK))]


def _fingerprint(outputs) -> str:
    return hashlib.sha256(b"".join(np.ascontiguousarray(x).tobytes() for x in outputs)).hexdigest()


_LOAD = """
import jax, jax.numpy as jnp
from jax.experimental import serialize_executable
jax.config.update("jax_enable_x64", True)
# A deserialized program does not set up what lowering does: jaxlib's LAPACK kernels
# (the eigenvalues) find their routines only once initialised, which lowering a LAPACK
# call does first (jaxlib.lapack.prepare_lapack_call); lowering one is the public way.
try:
    from jaxlib import lapack
    lapack._lapack.initialize()
except (ImportError, AttributeError):
    jax.jit(jnp.linalg.eigvals).lower(jax.ShapeDtypeStruct((2, 2), jnp.float64))
program = serialize_executable.deserialize_and_load(*pickle.loads(blob))
"""
"""How a stored program is loaded: here, and in the child process that checks a new one."""

_CHILD = f"""
import hashlib, pickle, sys
import numpy as np
blob = open(sys.argv[1], "rb").read()
{_LOAD}
outputs = [np.asarray(x) for x in program(*map(np.float64, {_CHECK!r}))]
print(hashlib.sha256(b"".join(np.ascontiguousarray(x).tobytes() for x in outputs)).hexdigest())
"""


def _deserialize(blob: bytes):
    scope = {"pickle": pickle, "blob": blob}
    exec(_LOAD, scope)  # noqa: S102 - our own constant code, shared with the checking child
    return scope["program"]


def _load(path: Path | None):
    """The stored program at ``path`` if it loads and runs, else None."""
    if path is None or not path.exists():
        return None
    try:
        program = _deserialize(path.read_bytes())
        _run(program)
    except Exception:  # noqa: BLE001 - a stale or damaged file: compile again
        return None
    return program


def _runs_in_a_new_process(path: Path, fingerprint: str) -> bool:
    """Whether a fresh Python loads the program at ``path`` and gets ``fingerprint``.

    A program that would crash a later start (a kernel that a fresh process lacks)
    is found here, once, in a child process, and never stored.
    """
    env = {**os.environ, "TF_CPP_MIN_LOG_LEVEL": "3"}
    try:
        done = subprocess.run(
            [sys.executable, "-c", _CHILD, str(path)], capture_output=True, env=env, timeout=300
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return done.returncode == 0 and done.stdout.decode().strip().endswith(fingerprint)


def _store(compiled, path: Path | None) -> bool:
    """Store ``compiled`` at ``path`` if it gives the same bits here and in a fresh process."""
    from jax.experimental import serialize_executable

    if path is None:
        return False
    try:
        blob = pickle.dumps(serialize_executable.serialize(compiled))
        want = _fingerprint(_run(compiled))
        same = _fingerprint(_run(_deserialize(blob))) == want
    except Exception:  # noqa: BLE001 - not serializable: run it, store nothing
        return False
    if not same:
        return False
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(blob)
        if not _runs_in_a_new_process(tmp, want):
            return False
        for old in path.parent.glob("snapshot-*.*"):
            if old.suffix in (".pkl", ".tried"):
                old.unlink(missing_ok=True)
        os.replace(tmp, path)
        return True
    except OSError:  # a read-only cache: run without storing
        return False
    finally:
        tmp.unlink(missing_ok=True)


def _compile_and_store(lowered, path: Path | None):
    """Compile ``lowered`` and `_store` it."""
    compiled = lowered.compile()
    _store(compiled, path)
    return compiled


def start(cache_dir=None) -> Future:
    """Load the stored program, or lower it here and compile it in a thread; once per process.

    Parameters
    ----------
    cache_dir : str or Path, optional
        Where programs are stored (default: JAX's compilation cache directory, if one is
        set, see `jaxsusp.enable_compilation_cache`; else nothing is stored).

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
    try:
        key = digest()
        path = _stored(cache_dir, key)
        program = _load(path)
        if program is not None:
            fut.set_result(program)
            return fut
        lowered = _lower(key)
    except Exception as err:  # noqa: BLE001 - raised again by `program`
        fut.set_exception(err)
        return fut

    def work():
        try:
            compiled = lowered.compile()
        except Exception as err:  # noqa: BLE001 - raised again by `program`
            fut.set_exception(err)
            return
        fut.set_result(compiled)  # the page can show the numbers; then store it
        if path is None or _store(compiled, path):
            return
        # XLA's cache had it (an earlier start stopped before storing it): compile once
        # afresh, under a name of its own, for the later starts; never twice per key.
        tried = path.with_suffix(".tried")
        if not tried.exists():
            try:
                tried.touch()
                _store(_lower(f"{key}_{os.getpid()}").compile(), path)
            except Exception:  # noqa: BLE001 - the next starts use XLA's cache
                pass

    threading.Thread(target=work, name="jaxsusp-explorer-compile", daemon=True).start()
    return fut


def ready() -> bool:
    """Whether the program is compiled (or failed to), so that `program` will not wait."""
    return start().done()


def program():
    """The compiled program (waits for `start`'s compilation if needed)."""
    return start().result()
