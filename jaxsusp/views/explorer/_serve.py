"""Serving the explorer: ``jaxsusp explore [--port N] [--no-browser]``."""

from __future__ import annotations

import logging
import sys
import time

from . import _program
from ._app import app


def warm_up():
    """Start compiling, in a background thread, the program that draws a design.

    Returns at once; with JAX's compilation cache filled by an earlier start the thread
    loads the compiled code instead of compiling it. The line of minima and the Pareto
    front of the first design start once its page has loaded.

    Examples
    --------
    >>> warm_up()
    """
    _program.start()


_ROUTINE = (
    "Failed sending message as connection was closed",
    "was scheduled to discard but came back to life",
)
"""Log messages of Bokeh and Panel about a browser tab closed or reloaded: routine, not
something for the user to act on."""


class _QuietRoutine(logging.Filter):
    """Drop `_ROUTINE` session messages; every other record (errors, a refused origin) passes."""

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        return not any(text in message for text in _ROUTINE)


def quiet_routine_logs():
    """Keep the routine session messages of Bokeh and Panel out of the terminal.

    Examples
    --------
    >>> import logging
    >>> quiet_routine_logs()
    >>> log = logging.getLogger("panel.io.document")
    >>> any(not f.filter(logging.makeLogRecord({"msg": "Failed sending message as connection "
    ...     "was closed"})) for f in log.filters)
    True
    """
    for name in ("bokeh.server.contexts", "bokeh.server.views.ws", "panel.io.document"):
        log = logging.getLogger(name)
        if not any(isinstance(f, _QuietRoutine) for f in log.filters):
            log.addFilter(_QuietRoutine())


def serve(port: int = 5006, open_browser: bool = True, *, address: str = "localhost"):
    """Serve the explorer at ``http://address:port/`` until interrupted (blocks).

    Parameters
    ----------
    port : int
        TCP port; 0 picks a free one.
    open_browser : bool
        Open the page in the default web browser once the server runs.
    address : str
        The interface to listen on.

    Examples
    --------
    >>> from jaxsusp.views.explorer import serve
    >>> serve(5006, open_browser=False)  # doctest: +SKIP
    jaxsusp explore: the design program loaded (0.0 s here)
    """
    import panel as pn

    from ... import enable_compilation_cache

    enable_compilation_cache()
    quiet_routine_logs()
    t0 = time.perf_counter()
    warm_up()  # at once if `jaxsusp explore` started it before Panel loaded
    how = "loaded" if _program.ready() else "compiling in the background"
    print(
        f"jaxsusp explore: the design program {how} ({time.perf_counter() - t0:.1f} s here)",
        file=sys.stderr,
        flush=True,
    )
    pn.serve(
        {"/": app},
        port=port,
        address=address,
        show=open_browser,
        title="jaxsusp explorer",
        websocket_origin=[f"{address}:{port}", f"127.0.0.1:{port}", f"localhost:{port}"],
        threaded=False,
        print_url=True,
    )
