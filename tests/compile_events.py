"""Test helper: the programs XLA compiles inside a block, from JAX's compile events."""

import contextlib

from jax import monitoring


@contextlib.contextmanager
def compiles():
    """Collect the names (``jit(name)``) of the programs XLA compiles inside the block."""
    names = []

    def listen(event, duration, **kw):
        if event == "/jax/core/compile/backend_compile_duration":
            names.append(str(kw.get("fun_name")))

    monitoring.register_event_duration_secs_listener(listen)
    try:
        yield names
    finally:
        monitoring.unregister_event_duration_listener(listen)
