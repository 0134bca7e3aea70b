"""The first-call notice of the public functions that compile; the on-disk cache itself is
`jaxsusp._jit.enable_compilation_cache` (re-exported here and as
`jaxsusp.enable_compilation_cache`)."""

from __future__ import annotations

import functools
import math
import os
import sys
import threading

from ._jit import default_cache_dir as default_cache_dir
from ._jit import enable_compilation_cache as enable_compilation_cache
from ._validate import is_traced

_SEEN: set[str] = set()
_ACTIVE = threading.local()


def first_call_notice(name: str, after_s: float = 3.0):
    """Decorator: if the first call of `name` in this process runs past `after_s`, say why.

    The first call of a study compiles its XLA programs (seconds); later calls, and
    later processes with the compilation cache, reuse them. So that users do not
    wonder whether a silent first call hangs, a line goes to stderr once, while the
    call runs, if it is still running after `after_s` seconds. A fast first call
    prints nothing, and no call after the first prints anything. Calls with traced
    arguments (the user's own `jax.jit`, `jax.vmap` or `jax.grad` around the
    function) pass straight through and do not count as the first call (the user's
    transformation compiles later, outside the function), and a call made inside
    another decorated function's first call prints nothing of its own. The wrapper
    keeps the function's name, docstring and signature (`functools.wraps`). The
    environment variable ``JAXSUSP_FIRST_CALL_NOTICE_S`` overrides `after_s` for every
    function (``inf`` silences the notices).

    Parameters
    ----------
    name
        the public name the notice gives, e.g. ``"minima_line"``.
    after_s
        seconds of the first call before the notice, default 3.

    Examples
    --------
    >>> from jaxsusp._cache import first_call_notice
    >>> @first_call_notice("double", after_s=10.0)
    ... def double(x):
    ...     return 2 * x
    >>> double(21)
    42
    """

    def decorate(fn):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            if name in _SEEN or is_traced(args, kwargs):
                return fn(*args, **kwargs)
            _SEEN.add(name)
            delay = _delay(after_s)
            if getattr(_ACTIVE, "on", False) or delay is None:
                return fn(*args, **kwargs)
            timer = threading.Timer(delay, _say, (name,))
            timer.daemon = True
            _ACTIVE.on = True
            timer.start()
            try:
                return fn(*args, **kwargs)
            finally:
                timer.cancel()
                _ACTIVE.on = False

        return wrapper

    return decorate


def _delay(after_s: float):
    """Seconds before the notice (``$JAXSUSP_FIRST_CALL_NOTICE_S`` if set), or None
    for no notice (inf, NaN or an unreadable value)."""
    try:
        delay = float(os.environ.get("JAXSUSP_FIRST_CALL_NOTICE_S", after_s))
    except ValueError:
        return None
    return max(delay, 0.0) if math.isfinite(delay) else None


def _say(name: str) -> None:
    import jax

    if jax.config.jax_compilation_cache_dir:
        later = "the on-disk cache keeps them for later runs"
    else:
        later = "jaxsusp.enable_compilation_cache() keeps them on disk for later runs"
    print(
        f"jaxsusp: {name} is compiling its programs (first call in this process; "
        f"later calls reuse them, and {later})...",
        file=sys.stderr,
        flush=True,
    )
