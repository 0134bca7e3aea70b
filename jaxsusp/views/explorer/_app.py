"""The explorer app: controls, live figures, numbers, buttons and the URL, wired together."""

from __future__ import annotations

import functools
import html
import math
import sys
import threading
import time
import traceback
import warnings
from concurrent.futures import Future, ThreadPoolExecutor
from urllib.parse import urlencode

import numpy as np
import panel as pn
from bokeh.models import Div

from ...model import ImplausibleSpringWarning
from . import _model, _program
from ._figures import SCALES, Figures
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


_SUP = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _sci(x, digits=4):
    """``x`` with a power of ten written as ×10ⁿ (never ``8e+06``)."""
    x = float(x)
    if x == 0 or not math.isfinite(x) or 1e-3 <= abs(x) < 1e5:
        return _g(x, digits)
    e = math.floor(math.log10(abs(x)))
    m = x / 10**e
    if round(m, digits - 1) >= 10:
        m, e = m / 10, e + 1
    return f"{m:.{digits}g}×10{str(e).translate(_SUP)}"


HOW_TO_READ = """
<div class="how-to-read" style="font-size: 9.5pt; line-height: 1.35">
<b>How to read the ride plane.</b> Each design is a point: Φ, its RMS wheel travel,
across; U, its RMS sprung-mass acceleration, up (both dimensionless, over r ∈ [0, 20]).
<b>Lower left is better</b>: a smoother ride with less travel.
<ul style="padding-left: 1.1em; margin: 0.3em 0">
<li>The <b>black line of minima</b> is the least U for each reservoir (ε₂), the
orifice (ε₄) tuned for ride alone.</li>
<li>The <b>red Pareto front</b> is the least U at each Φ: no design lies below it.</li>
<li>A design <b>off the front</b> can gain in both. The buttons move it to the point of
equal U and least Φ (point 2) or of equal Φ and least U (point 3).</li>
</ul>
Hover over a curve to read its values; click a legend entry to hide a curve.
</div>
"""
"""The note beside the ride plane."""

_NUMBERS_CSS = """
<style>
div.number-groups { display: flex; flex-wrap: wrap; gap: 4px 14px; align-items: flex-start; }
table.numbers { border-collapse: collapse; font-size: 10pt; flex: 1 1 300px; max-width: 460px; }
table.numbers td, table.numbers th { padding: 1px 6px; border-bottom: 1px solid #eee; }
table.numbers th { text-align: left; background: #eceff1; font-weight: 600; }
table.numbers td.v { text-align: right; font-variant-numeric: tabular-nums;
  font-family: ui-monospace, monospace; }
table.numbers td.u { color: #555; }
</style>
"""


class Explorer:
    """One session of the explorer: the current (always valid) design and what shows it.

    Parameters
    ----------
    query : mapping, optional
        URL query parameters (see `_model.parse_state`): the mode, ``eps1..eps4``, car
        fields, ``V_20``, ``C``, road and speed; an invalid one shows an error and the
        default state.

    Examples
    --------
    >>> ex = Explorer({"eps2": "0.5"})
    >>> ex.error.visible, float(ex.design.eps2)
    (True, 5.18)
    >>> ex = Explorer({"mode": "physical", "m_s": "400", "V_20": "0.01"})
    >>> ex.controls.mode.value, round(float(ex.design.eps1), 6)
    ('physical', 0.125)
    """

    def __init__(self, query=None):
        self.design, self.phys, self._syncing = _model.DEFAULT, None, False
        self.state = _model.DEFAULT_STATE
        self.spring = None  # an uploaded AirSpring, or None for the linear laws
        self._mapped_from = None  # the design last mapped onto the car (mode switch)
        self.last_redraw_s = float("nan")
        self.controls = c = Controls(self.design)
        self.figures = Figures()
        self.scale = pn.widgets.RadioButtonGroup(
            options=list(SCALES), value=SCALES[0], color="light", width=160
        )
        self.scale.param.watch(lambda e: self.figures.set_scale(e.new), "value")
        # HTML panes, not Markdown ones: the Markdown parser costs the first session 0.5 s.
        self.error = pn.pane.HTML("", visible=False, sizing_mode="stretch_width", styles=_ALERT)
        # A bare Bokeh Div: a text change is one property message (an HTML pane rebuilds its
        # styles on every update).
        self.numbers = Div(text=self._busy_html(), sizing_mode="stretch_width", min_width=280)
        self.status = pn.pane.HTML("", sizing_mode="stretch_width")
        self.note = pn.pane.HTML("", sizing_mode="stretch_width", visible=False)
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
        for w in (*c.car.values(), c.V_20, c.C, c.road, c.speed):
            w.param.watch(self._on_physical, "value")
        c.mode.param.watch(self._on_mode, "value")
        c.upload.param.watch(self._on_upload, "value")
        c.linear_spring.on_click(self._on_linear_spring)
        c.to_line.on_click(lambda _: self._move(_model.to_line_of_minima))
        c.to_p2.on_click(lambda _: self._move(lambda d: _model.to_point(d, 2)))
        c.to_p3.on_click(lambda _: self._move(lambda d: _model.to_point(d, 3)))
        state, message = _model.parse_state(query or {}, self.state)
        self._apply_state(state)
        if message:
            self._fail(message)

    def _apply_state(self, state):
        """Set every control to ``state`` and show its design (without writing the URL)."""
        c = self.controls
        self.state = state
        self._syncing = True
        try:
            c.mode.value = state.mode
            c.show_car(state.car)
            c.show_hardware(state.V_20, state.C)
            c.road.value, c.speed.value = state.road, float(state.speed)
        finally:
            self._syncing = False
        physical = state.mode == "physical"
        c.set_eps_disabled(physical)
        c.physical_box.visible = physical
        c.set_spring(None)
        missing = state.spring
        self.state = state._replace(spring=None)
        if physical:
            try:
                p = _model.physical_state(self.state)
            except ValueError as err:
                self._fail(f"not a valid car or hardware: {err}")
                return
            self.set_design(p.design, phys=p, update_url=False)
        else:
            self.set_design(state.design, update_url=False)
        if missing is not None:  # after the redraw, which clears old messages
            self._fail(
                f"this link was made with an uploaded spring ({missing}), which a URL "
                "cannot carry: upload it again (physical mode); the linear laws are shown"
            )

    def panel(self):
        """The app's layout: a template with a header, the controls in its sidebar."""
        f = self.figures
        pn.config.global_loading_spinner = True  # a spinner from the first paint
        side = self.controls.sidebar()
        numbers = pn.pane.Bokeh(self.numbers, sizing_mode="stretch_width")
        plane = pn.Row(
            pn.pane.Bokeh(f.plane, sizing_mode="stretch_width", min_width=300),
            pn.Column(self.note_pane(), width=240),
            sizing_mode="stretch_width",
        )
        main = pn.Column(
            self.error,
            self.status,
            self.note,
            numbers,
            pn.Row(pn.pane.HTML("<b>Transmissibility scale</b>"), self.scale),
            pn.pane.Bokeh(f.freq, sizing_mode="stretch_width"),
            pn.pane.Bokeh(f.freq_db, sizing_mode="stretch_width"),
            pn.pane.Bokeh(f.step, sizing_mode="stretch_width"),
            plane,
            sizing_mode="stretch_width",
        )
        if not _served():
            return pn.Row(pn.Column(side, width=340), main, sizing_mode="stretch_width")
        template = pn.template.BootstrapTemplate(
            title="jaxsusp explorer: air suspension design",
            header_background="#37474f",
            sidebar_width=350,
            sidebar=[side],
            main=[main],
        )
        return template

    def note_pane(self):
        """The "how to read this" note beside the ride plane."""
        return pn.pane.HTML(HOW_TO_READ, sizing_mode="stretch_width")

    def _fail(self, message):
        self.error.object = html.escape(message)
        self.error.visible = True

    def _busy_html(self):
        return (
            "<div data-q='busy' style='padding: 8px; color: #37474f'>"
            "<span style='display: inline-block; width: 14px; height: 14px; border: 3px solid "
            "#cfd8dc; border-top-color: #37474f; border-radius: 50%; animation: jx-spin 1s "
            "linear infinite; vertical-align: middle'></span>&nbsp; computing the design…"
            "<style>@keyframes jx-spin { to { transform: rotate(360deg); } }</style></div>"
        )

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
            self.numbers.text = self._busy_html()
            self.status.object = "compiling the design program (first start only)…"
            self._ensure_poller()
            return
        try:
            snap = _model.snapshot(design)
        except ValueError as err:
            self._fail(f"not a valid design: {err}")
            return
        self.design, self.phys = design, phys
        c = self.controls
        if phys is None:
            self.state = self.state._replace(mode="dimensionless", design=design)
        else:
            V_20, C = c.hardware_values()
            self.state = self.state._replace(
                mode="physical",
                design=design,
                car=c.car_fields(),
                V_20=V_20,
                C=C,
                road=c.road.value,
                speed=float(c.speed.value),
            )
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

        def row(name, value, unit, q=None, tip=""):
            dq = f" data-q='{q}'" if q else ""
            return (
                f"<tr title='{html.escape(tip)}'><td>{name}</td>"
                f"<td class='v'{dq}>{value}</td><td class='u'>{unit}</td></tr>"
            )

        def head(text):
            # Each group is a table of its own, so that the groups wrap side by side.
            return f"</table><table class='numbers'><tr><th colspan='3'>{text}</th></tr>"

        rows = [
            head("Criteria, band r ∈ [0, 20] (docs/model.md §6)"),
            row("U, RMS sprung-mass acceleration", _g(snap.U), "–", "U"),
            row("Φ, RMS wheel travel", _g(snap.Phi), "–", "Phi"),
            row("γ, RMS tyre (holding) force", _g(snap.gamma), "–", "gamma"),
            head("Design"),
        ]
        names = {"eps1": "ε₁ = mᵤ/mₛ", "eps2": "ε₂ = kₛ/kₛᵥ", "eps3": "ε₃ = kₛ/kₜ"}
        names["eps4"] = "ε₄ = ωₛTε₂"
        rows += [row(names[k], f"<span data-q='{k}'>{_g(v)}</span>", "–") for k, v in e.items()]
        rows.append(head("Natural frequencies (poles of Q, docs/model.md §5)"))
        order = np.argsort(snap.frequencies)
        kinds = ["body", "wheel hop"] if len(order) == 2 else [f"mode {i + 1}" for i in order]
        om = None if self.phys is None else float(self.phys.car.omega_s)
        for n, i in enumerate(order):
            w, z = float(snap.frequencies[i]), float(snap.damping[i])
            rows.append(row(f"{kinds[n]}, r = |s̃|", _g(w, 6), "–", f"r{n + 1}"))
            if om is not None:
                rows.append(row(f"{kinds[n]}, f", _g(w * om / (2 * math.pi), 5), "Hz", f"f{n + 1}"))
            rows.append(row(f"{kinds[n]}, damping ζ", _g(z, 4), "–", f"zeta{n + 1}"))
        if self.phys is not None:
            p = self.phys
            rows += [
                head("Hardware"),
                row("V₂₀, reservoir volume", f"<span data-q='V_20'>{_g(p.V_20 * 1e3)}</span>", "L"),
                row(
                    "R_F, orifice resistance (eq. 21)",
                    f"<span data-q='R_F'>{_sci(p.R_F)}</span>",
                    "Pa/(kg/s)",
                ),
                row("C, ISO 6358 conductance", f"<span data-q='C'>{_sci(p.C)}</span>", "m³/(s·Pa)"),
                row("", _g(p.C * 1e8, 4), "dm³/(s·bar)"),
                row("ωₛ, body frequency scale", _g(float(p.car.omega_s), 5), "rad/s"),
            ]
            rows += self._road_rows(row, head, snap.design, p)
        ms = f"<span data-q='redraw_ms'>{1e3 * compute_s:.0f}</span>"
        foot = f"<div style='color: grey; font-size: 9pt'>computed in {ms} ms</div>"
        body = "".join(rows).removeprefix("</table>")
        return _NUMBERS_CSS + "<div class='number-groups'>" + body + "</table></div>" + foot

    def _road_rows(self, row, head, design, p):
        from ...criteria import road_response

        c = self.controls
        road, speed = c.road.value, float(c.speed.value)
        try:
            r = road_response(design, p.car, road, speed)
        except ValueError as err:
            return [head("Road"), row(html.escape(str(err)), "", "")]
        return [
            head(f"On an ISO 8608 class {road} road at {speed:g} m/s ({3.6 * speed:.0f} km/h)"),
            row("a_w, Wk-weighted RMS acceleration", _g(float(r.acc_wk_rms), 4), "m/s²", "acc_wk"),
            row("RMS acceleration", _g(float(r.acc_rms), 4), "m/s²", "acc"),
            row("RMS suspension travel", _g(1e3 * float(r.travel_rms), 4), "mm", "travel"),
            row("RMS dynamic tyre load", _g(float(r.tyre_force_rms), 4), "N", "tyre"),
            row("  of the static wheel load", _g(100 * float(r.tyre_load_ratio), 3), "%"),
        ]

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
        self.status.object = f"computing the line of minima and Pareto front for ε₁ = {_g(key[0])}, ε₃ = {_g(key[1])} (once)…"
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
        state = self.state._replace(spring=self.controls.upload.filename if self.spring else None)
        search = "?" + urlencode(_model.state_query(state))
        if loc.search != search:
            loc.search = search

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

    def _physical(self):
        V_20, C = self.controls.hardware_values()
        state = self.state._replace(car=self.controls.car_fields(), V_20=V_20, C=C)
        return _model.physical_state(state, self.spring)

    @_reported
    def _on_physical(self, _event=None):
        if self._syncing or self.controls.mode.value != "physical":
            return
        try:
            p = self._physical()
        except ValueError as err:
            self._fail(f"not a valid car or hardware: {err}")
            return
        self.set_design(p.design, phys=p)

    @_reported
    def _on_mode(self, event):
        if self._syncing:
            return
        c, physical = self.controls, event.new == "physical"
        if not physical:
            c.set_eps_disabled(False)
            c.physical_box.visible = False
            self.note.visible = False
            design, before = self.design, self._mapped_from
            if before is not None and all(
                math.isclose(a, b, rel_tol=1e-9)
                for a, b in zip(
                    _model.fields_of(design).values(), _model.fields_of(before).values()
                )
            ):
                design = before  # the design mapped to the car, not its rounded image
            self.set_design(design)  # the same design, now on the eps sliders
            return
        if not self._match_hardware(self.design):
            self._syncing = True
            try:
                c.mode.value = "dimensionless"
            finally:
                self._syncing = False
            return
        c.set_eps_disabled(True)
        c.physical_box.visible = True
        self._on_physical()

    def _match_hardware(self, design):
        """Set the car and hardware inputs to realise ``design`` exactly; False if unreachable."""
        try:
            car, V_20, C, note = _model.car_for_design(
                self.controls.car_fields(), design, self.spring
            )
        except ValueError as err:
            self._fail(f"this design is not reachable with this car's air spring: {err}")
            return False
        self._syncing = True
        try:
            self.controls.show_car(car)
            self.controls.show_hardware(V_20, C)
        finally:
            self._syncing = False
        self._mapped_from = design
        moved = "mᵤ and kₜ follow ε₁ and ε₃; V₂₀ and C are sized for ε₂ and ε₄"
        self.note.object = f"<small>Same design on the car: {moved}" + (
            f"; {html.escape(note)}.</small>" if note else ".</small>"
        )
        self.note.visible = True
        return True

    @_reported
    def _on_upload(self, event):
        if event.new is None:
            return
        name = self.controls.upload.filename or "upload.csv"
        try:
            # A unit slip the readers warn about is shown on the page, beside the spring.
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                spring = _model.read_spring_csv(event.new, name)
            slips = []
            for w in caught:
                if issubclass(w.category, ImplausibleSpringWarning):
                    slips.append(str(w.message))
                else:
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            h = self.controls.car_fields()["h_0"]
            lo, hi = float(spring.height[0]), float(spring.height[-1])
            if not lo <= h <= hi:
                mid = 0.5 * (lo + hi)
                self._syncing = True
                try:
                    self.controls.car["h_0"].value = mid
                finally:
                    self._syncing = False
            self.spring = spring
            p = self._physical()
        except (ValueError, AttributeError) as err:
            self.spring = None
            self._fail(f"{name}: not a usable spring: {err}")
            return
        self.controls.set_spring(name, slips)
        self.set_design(p.design, phys=p)

    @_reported
    def _on_linear_spring(self, _event=None):
        self.spring = None
        self.controls.set_spring(None)
        self._on_physical()

    @_reported
    def _move(self, how):
        try:
            design = how(self.design)
        except ValueError as err:
            self._fail(str(err))
            return
        if self.controls.mode.value == "physical":
            if not self._match_hardware(design):
                return
            self._on_physical()
        else:
            self.set_design(design)


def app(query=None):
    """The explorer as a Panel object: ``app()`` in a notebook cell shows it inline.

    Parameters
    ----------
    query : mapping of str to str, optional
        The state to start from (``eps1..eps4``, ``mode``, car fields, ``V_20``, ``C``,
        ``road``, ``speed``); when served, the page's URL query parameters.

    Returns
    -------
    panel.Row or panel.template.BootstrapTemplate
        The layout: controls on the left; the numbers and the live figures on the
        right (in a template with a header when served).

    Examples
    --------
    >>> layout = app({"eps2": "3.0"})
    >>> type(layout).__name__
    'Row'
    """
    if query is None and pn.state.curdoc is not None and pn.state.curdoc.session_context:
        query = pn.state.session_args
    return Explorer(query).panel()
