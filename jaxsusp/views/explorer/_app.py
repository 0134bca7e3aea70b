"""The explorer app: controls, live figures, numbers, buttons and the URL, wired together."""

from __future__ import annotations

import functools
import html
import math
import sys
import threading
import time
import traceback
from concurrent.futures import Future, ThreadPoolExecutor

import panel as pn
from bokeh.models import Div

from . import _model, _program
from ._figures import Figures
from ._widgets import Controls

REFERENCES = _model.References()
"""Lines of minima and Pareto fronts, shared by every session of the process."""
_POOL = ThreadPoolExecutor(max_workers=1, thread_name_prefix="jaxsusp-references")
_PENDING: dict = {}
_LOCK = threading.Lock()


def references_future(eps1: float, eps3: float, start: bool = True):
    """A future of ``REFERENCES.get(eps1, eps3)``, computed once per (eps1, eps3) in a thread.

    Ones kept on disk by an earlier run are done at once; with ``start=False``, only
    those and one already started are returned (else None).

    Examples
    --------
    >>> references_future(0.15, 0.2) is references_future(0.15, 0.2, start=False)
    True
    """
    key = (round(float(eps1), 9), round(float(eps3), 9))
    with _LOCK:
        if key not in _PENDING:
            kept = REFERENCES.stored(*key)  # on disk from an earlier run: no thread
            if kept is not None:
                _PENDING[key] = Future()
                _PENDING[key].set_result(kept)
            elif start:
                _PENDING[key] = _POOL.submit(REFERENCES.get, *key)
        return _PENDING.get(key)


def _served() -> bool:
    """Whether this runs in a served session (with Bokeh's event loop), not plain Python."""
    doc = pn.state.curdoc
    return doc is not None and doc.session_context is not None


def _reported(method):
    """Run a widget callback; an unexpected error goes to the page and the server log.

    A callback that raises inside Bokeh's event loop leaves the page frozen and silent;
    this shows the error instead, so the user knows the numbers are stale.
    """

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except Exception as err:  # noqa: BLE001 - shown to the user, logged in full
            traceback.print_exc(file=sys.stderr)
            self._fail(f"internal error ({type(err).__name__}: {err}); the numbers may be stale")

    return wrapper


_ALERT = {
    "background": "#f8d7da",
    "color": "#58151c",
    "border": "1px solid #f1aeb5",
    "border-radius": "6px",
    "padding": "0 12px",
}
"""The style of the error message (Bootstrap's danger alert colours)."""


def _g(x, digits=7):
    return f"{x:.{digits}g}"


class Explorer:
    """One session of the explorer: the current (always valid) design and what shows it.

    Parameters
    ----------
    query : mapping, optional
        URL query parameters ``eps1..eps4``; an invalid design shows an error and
        the default design (the paper's ride point 1).

    Examples
    --------
    >>> ex = Explorer({"eps2": "0.5"})
    >>> ex.error.visible, float(ex.design.eps2)
    (True, 5.18)
    """

    def __init__(self, query=None):
        self.design, self.phys, self._syncing = _model.DEFAULT, None, False
        self.last_redraw_s = float("nan")
        self.controls = c = Controls(self.design)
        self.figures = Figures()
        # HTML panes, not Markdown ones: the Markdown parser costs the first session 0.5 s.
        self.error = pn.pane.HTML("", visible=False, sizing_mode="stretch_width", styles=_ALERT)
        # A bare Bokeh Div: a text change is one property message (an HTML pane rebuilds its
        # styles on every update), and a fixed size spares the browser a re-layout.
        self.numbers = Div(text="", width=360, height=250)
        self.status = pn.pane.HTML("", sizing_mode="stretch_width")
        self._shown_refs = None  # the (eps1, eps3) whose references are drawn
        self._poller = None
        self._pending = None  # (design, phys, update_url) waiting for the first compilation
        # Served, the references start once the page shows (their tracing would slow
        # the first page); a session that finds them done shows them at once.
        self._loaded = not _served()
        if not self._loaded:
            pn.state.onload(self._on_load)
        for w in (c.eps1, c.eps2, c.eps3, c.eps4):
            w.param.watch(self._on_eps, "value")
        for w in (*c.car.values(), c.V_20, c.C):
            w.param.watch(self._on_physical, "value")
        c.mode.param.watch(self._on_mode, "value")
        c.to_line.on_click(lambda _: self._move(_model.to_line_of_minima))
        c.to_p2.on_click(lambda _: self._move(lambda d: _model.to_point(d, 2)))
        c.to_p3.on_click(lambda _: self._move(lambda d: _model.to_point(d, 3)))
        design, message = _model.parse_query(query or {}, self.design)
        self.set_design(design, update_url=False)
        if message:
            self._fail(message)

    def panel(self):
        """The app's layout (a Panel `Row`)."""
        f = self.figures
        side = self.controls.sidebar(self.error, pn.pane.Bokeh(self.numbers), self.status)
        return pn.Row(side, pn.Column(f.freq, f.step, f.plane, sizing_mode="stretch_width"))

    def _fail(self, message):
        self.error.object = html.escape(message)
        self.error.visible = True

    def set_design(self, design, phys=None, update_url=True):
        """Show ``design`` (and the hardware ``phys`` in the physical mode) everywhere."""
        t0 = time.perf_counter()
        if not _program.ready() and _served():
            # The first start compiles the program in a thread: show the page now and
            # the numbers when it is done (`_poll`).
            self._pending = (design, phys, update_url)
            self._syncing = True
            try:
                self.controls.show_design(design)
            finally:
                self._syncing = False
            self.status.object = "compiling the design program (first start only)…"
            self._ensure_poller()
            return
        try:
            snap = _model.snapshot(design)
        except ValueError as err:
            self._fail(f"not a valid design: {err}")
            return
        self.design, self.phys = design, phys
        with pn.io.hold():  # one message to the browser for the whole redraw
            if self.error.visible:
                self.error.visible = False
            self._syncing = True
            try:
                self.controls.show_design(design)
            finally:
                self._syncing = False
            self.figures.show(snap, None if phys is None else float(phys.car.omega_s))
            self.numbers.text = self._numbers_html(snap, time.perf_counter() - t0)
            self._show_references()
            if update_url:
                self._update_url()
        self.last_redraw_s = time.perf_counter() - t0

    def _numbers_html(self, snap, compute_s):
        e = _model.fields_of(snap.design)
        rows = [
            f"<b>U</b> = <span class='num' data-q='U'>{_g(snap.U)}</span>",
            f"<b>Φ</b> = <span class='num' data-q='Phi'>{_g(snap.Phi)}</span>",
            f"<b>γ</b> = <span class='num' data-q='gamma'>{_g(snap.gamma)}</span>",
            "design: "
            + ", ".join(f"{k} = <span data-q='{k}'>{_g(v)}</span>" for k, v in e.items()),
        ]
        freqs = ", ".join(
            f"{_g(w, 6)} (ζ = {_g(z, 5)})" for w, z in zip(snap.frequencies, snap.damping)
        )
        rows.append(f"natural frequencies r = |s̃|: {freqs}")
        if self.phys is not None:
            p, om = self.phys, float(self.phys.car.omega_s)
            hz = ", ".join(f"{_g(w * om / (2 * math.pi), 6)} Hz" for w in snap.frequencies)
            rows += [
                f"natural frequencies f: {hz}",
                f"V_20 = <span data-q='V_20'>{_g(p.V_20 * 1e3)}</span> L",
                f"R_F = <span data-q='R_F'>{_g(p.R_F)}</span> Pa/(kg/s)",
                f"C = <span data-q='C'>{_g(p.C)}</span> m³/(s·Pa)",
            ]
        ms = f"<span data-q='redraw_ms'>{1e3 * compute_s:.0f}</span>"
        rows.append(f"<span style='color: grey; font-size: 9pt'>computed in {ms} ms</span>")
        return "<div class='numbers'>" + "<br>".join(rows) + "</div>"

    def _show_references(self):
        """Draw the references of the design's (eps1, eps3), or say they come; True once drawn."""
        e = _model.fields_of(self.design)
        key = (e["eps1"], e["eps3"])
        if self._shown_refs == key:
            return True
        fut = references_future(*key, start=self._loaded)
        if fut is not None and fut.done():
            self._shown_refs = key
            self.figures.show_references(fut.result())
            self.status.object = ""
            return True
        if self._shown_refs is not None:
            self._shown_refs = None
            self.figures.show_references(None)
        self.status.object = f"computing the line of minima and Pareto front for ε1 = {_g(key[0])}, ε3 = {_g(key[1])} (once)…"
        self._ensure_poller()
        return False

    def _ensure_poller(self):
        if self._poller is None:
            self._poller = pn.state.add_periodic_callback(self._poll, period=100)

    def _on_load(self):
        self._loaded = True

    @_reported
    def _poll(self):
        if self._pending is not None:
            if not _program.ready():
                return
            pending, self._pending = self._pending, None
            self.set_design(*pending)
        if self._pending is None and self._show_references():
            self._poller.stop()
            self._poller = None

    def _update_url(self):
        loc = pn.state.location
        if loc is None or pn.state.curdoc is None or pn.state.curdoc.session_context is None:
            return
        loc.update_query(**{k: repr(v) for k, v in _model.fields_of(self.design).items()})

    @_reported
    def _on_eps(self, _event):
        if self._syncing or self.controls.mode.value == "physical":
            return
        try:
            design = _model.as_design(**self.controls.eps_values())
        except ValueError as err:
            self._fail(str(err))
            return
        self.set_design(design)

    @_reported
    def _on_physical(self, _event=None):
        if self._syncing or self.controls.mode.value != "physical":
            return
        try:
            p = _model.physical(self.controls.car_fields(), *self.controls.hardware_values())
        except ValueError as err:
            self._fail(f"not a valid car or hardware: {err}")
            return
        self.set_design(p.design, phys=p)

    @_reported
    def _on_mode(self, event):
        c, physical = self.controls, event.new == "physical"
        for w in (c.eps1, c.eps2, c.eps3, c.eps4):
            w.disabled = physical
        c.physical_box.visible = physical
        if not physical:
            self.set_design(self.design)
            return
        self._match_hardware(self.design)
        self._on_physical()

    def _match_hardware(self, design):
        """Set the hardware sliders to realise ``design``'s eps2, eps4 on the car, if reachable."""
        try:
            car = _model.physical(self.controls.car_fields(), *self.controls.hardware_values()).car
        except ValueError:
            return False
        hw = _model.hardware_for(car, design)
        if hw is None:
            return False
        self._syncing = True
        try:
            self.controls.show_hardware(*hw)
        finally:
            self._syncing = False
        return True

    @_reported
    def _move(self, how):
        try:
            design = how(self.design)
        except ValueError as err:
            self._fail(str(err))
            return
        if self.controls.mode.value == "physical":
            if not self._match_hardware(design):
                self._fail("that design is not reachable with this car's air spring")
                return
            self._on_physical()
        else:
            self.set_design(design)


def app(query=None):
    """The explorer as a Panel object: ``app()`` in a notebook cell shows it inline.

    Parameters
    ----------
    query : mapping of str to str, optional
        ``eps1..eps4`` to start from; when served, the page's URL query parameters.

    Returns
    -------
    panel.Row
        The layout: controls and numbers on the left, the three live figures on the right.

    Examples
    --------
    >>> layout = app({"eps2": "3.0"})
    >>> type(layout).__name__
    'Row'
    """
    if query is None and pn.state.curdoc is not None and pn.state.curdoc.session_context:
        query = pn.state.session_args
    return Explorer(query).panel()
