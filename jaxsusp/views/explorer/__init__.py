"""The design explorer in the browser (Panel on Bokeh): ``app()``, `serve`, and the CLI parser.

`add_parser` and `main` (the ``jaxsusp explore`` command) import neither Panel nor
Bokeh, so that building the ``jaxsusp`` command line stays fast; `Explorer`, `app`
and `serve` load them on first use. What a page shows is also available without
Panel: `snapshot` (a `Snapshot` of one design's curves, criteria and poles) and
`physical_mode` (the `PhysicalMode`: the car, reservoir and orifice of the page's
physical mode and the design they make; `jaxsusp.model.physical_designs` gives a
grid of them), and the page's state as its URL carries it (`PageState`, `parse_state`,
`state_query`), loaded on first use too. ``jaxsusp explore`` starts the explorer's
compiled program before it loads Panel (see `main`), whatever was imported before.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._cli import add_parser as add_parser
from ._cli import main as main

if TYPE_CHECKING:  # loaded on first use (Panel and Bokeh; or JAX): see __getattr__
    from ._app import Explorer as Explorer
    from ._app import app as app
    from ._model import PageState as PageState
    from ._model import PhysicalMode as PhysicalMode
    from ._model import Snapshot as Snapshot
    from ._model import parse_state as parse_state
    from ._model import physical_mode as physical_mode
    from ._model import snapshot as snapshot
    from ._model import state_query as state_query
    from ._serve import serve as serve

__all__ = [
    "Explorer",
    "PageState",
    "PhysicalMode",
    "Snapshot",
    "add_parser",
    "app",
    "main",
    "parse_state",
    "physical_mode",
    "serve",
    "snapshot",
    "state_query",
]

_PANEL = {
    "Explorer": "._app",
    "app": "._app",
    "serve": "._serve",
    "PageState": "._model",
    "PhysicalMode": "._model",
    "Snapshot": "._model",
    "physical_mode": "._model",
    "snapshot": "._model",
    "parse_state": "._model",
    "state_query": "._model",
}


def __getattr__(name):
    if name in _PANEL:
        import importlib

        return getattr(importlib.import_module(_PANEL[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_PANEL))
