"""Machinery of `jaxsusp._xarray`: fields, coordinates and inputs to an `xarray.Dataset`."""

from __future__ import annotations

import dataclasses
import numbers
import sys
from importlib import metadata

import numpy as np

from ._units import UNITS as UNITS  # the one units table: coordinates with a known name

EXTRA = 'pip install "jaxsusp[distributed]"'
"""The install command that brings xarray (and zarr, dask)."""


def _xr():
    try:
        import xarray
    except ImportError as err:  # pragma: no cover - the test environment has xarray
        raise ImportError(f"to_xarray needs xarray, which comes with: {EXTRA}") from err
    return xarray


RESULT_NAMES = (
    "successful", "max_steps_reached", "singular", "breakdown", "stagnation", "conlim",
    "nonfinite_input", "nonlinear_max_steps_reached", "nonlinear_divergence", "nonfinite",
    "dt_min_reached", "event_occurred", "max_steps_rejected", "internal_error",
)  # fmt: skip
"""The items of `diffrax.RESULTS` a ``result`` field's attributes name (those the
installed diffrax has)."""


def _is_result(x) -> bool:
    """Whether ``x`` is a `diffrax.RESULTS` item (diffrax is imported once one exists)."""
    diffrax = sys.modules.get("diffrax")
    return diffrax is not None and isinstance(x, diffrax.RESULTS)


def _code(item) -> np.ndarray:
    """The int codes of a `diffrax.RESULTS` item: its one pytree leaf."""
    import jax

    (leaf,) = jax.tree_util.tree_leaves(item)
    return np.asarray(leaf)


def _result_flags() -> list[tuple[int, str]]:
    """``(code, name)`` of every item of `RESULT_NAMES` in the installed diffrax, by code."""
    import diffrax

    items = [(n, getattr(diffrax.RESULTS, n, None)) for n in RESULT_NAMES]
    return sorted((int(_code(it)), n) for n, it in items if it is not None)


def _array(x) -> np.ndarray:
    """A field as a NumPy array; a `diffrax.RESULTS` item as its int codes."""
    return _code(x) if _is_result(x) else np.asarray(x)


def _attr(out: dict, key: str, v) -> None:
    """Put input ``v`` in ``out`` as netCDF-safe attributes, objects flattened as ``key_field``."""
    if v is None or isinstance(v, str):
        out[key] = "None" if v is None else v
    elif isinstance(v, (bool, np.bool_)):
        out[key] = int(v)
    elif isinstance(v, numbers.Number):
        out[key] = v.item() if isinstance(v, np.generic) else v
    elif hasattr(v, "_fields") or dataclasses.is_dataclass(v):
        names = v._fields if hasattr(v, "_fields") else [f.name for f in dataclasses.fields(v)]
        for name in names:
            _attr(out, f"{key}_{name}", getattr(v, name))
    elif isinstance(v, (list, tuple)) and all(isinstance(e, str) for e in v):
        out[key] = ", ".join(v)
    else:
        a = np.asarray(v)
        if a.dtype.kind == "b":
            a = a.astype(np.int8)
        if a.dtype.kind not in "iuf":
            out[key] = str(v)
        else:
            out[key] = a.item() if a.ndim == 0 else a.ravel().tolist()


def _attrs(kind: str, inputs: dict) -> dict:
    out = {"jaxsusp_result": kind}
    try:
        out["jaxsusp_version"] = metadata.version("jaxsusp")
    except metadata.PackageNotFoundError:  # pragma: no cover - the package is installed
        out["jaxsusp_version"] = "unknown"
    for key, value in inputs.items():
        _attr(out, key, value)
    return out


def _coord(name, value):
    if isinstance(value, tuple) and len(value) == 2 and isinstance(value[1], str):
        return np.asarray(value[0]), value[1]
    if name not in UNITS:
        raise ValueError(
            f"coords[{name!r}]: give its units as (values, units); units are known only for "
            f"{', '.join(UNITS)}"
        )
    return np.asarray(value), UNITS[name]


def _names(shape, dims, defaults, coords):
    """Dimension names and the coordinate variables: (names, {name: (dims, values, units)})."""
    nd = len(shape)
    if dims is not None and len(dims) != nd:
        raise ValueError(f"dims must name the {nd} batch dimensions {shape}; got {dims!r}")
    names = list(dims) if dims is not None else list(defaults[:nd]) + [None] * (nd - len(defaults))
    placed = {}
    for name, value in coords.items():
        a, units = _coord(name, value)
        try:
            fits = a.ndim <= nd and np.broadcast_shapes(a.shape, shape) == tuple(shape)
        except ValueError:
            fits = False
        if not fits:
            raise ValueError(f"coords[{name!r}] of shape {a.shape} does not broadcast to {shape}")
        padded = a.reshape((1,) * (nd - a.ndim) + a.shape)
        varying = [i for i, s in enumerate(padded.shape) if s != 1]
        if a.ndim and not varying and shape[-1] == 1:
            varying = [nd - 1]  # a length-1 axis of its own
        if not varying:
            placed[name] = ((), a.reshape(()), units)
        elif len(varying) == 1:
            i = varying[0]
            if names[i] is None and name not in names:
                names[i] = name
            placed[name] = (i, padded.reshape(-1), units)
        else:
            placed[name] = (None, np.broadcast_to(padded, shape), units)
    names = [n if n is not None else f"dim_{i}" for i, n in enumerate(names)]
    out = {}
    for name, (where, a, units) in placed.items():
        d = () if where == () else tuple(names) if where is None else (names[where],)
        out[name] = (d, a, units)
    return tuple(names), out


def dataset(kind, fields, spec, *, shape, coords=None, dims=None, defaults=(), inputs=None):
    """The Dataset of ``fields`` (name -> array of ``shape`` or 0-d), described by ``spec``.

    ``spec`` maps each field to (units, long_name); ``coords`` adds coordinates
    (name -> values or (values, units)); each 1-D one names the batch axis it
    runs along, unless ``dims`` (or the type's ``defaults``) names it.
    """
    xr = _xr()
    shape = tuple(shape)
    names, cvars = _names(shape, dims, defaults, dict(coords or {}))
    data = {}
    for name, value in fields.items():
        a = _array(value)
        if a.ndim:  # a field that varies along some batch axes only is repeated along the others
            a = np.broadcast_to(a, shape)
        units, long_name = spec[name]
        data[name] = xr.Variable(names if a.ndim else (), a, dict(units=units, long_name=long_name))
        if name == "result" and _is_result(value):
            codes = _result_flags()
            data[name].attrs.update(
                flag_values=[c for c, _ in codes], flag_meanings=" ".join(n for _, n in codes)
            )
    cv = {
        n: xr.Variable(d, a, dict(units=u, long_name=spec.get(n, (u, n))[1]))
        for n, (d, a, u) in cvars.items()
    }
    return xr.Dataset(data, coords=cv, attrs=_attrs(kind, dict(inputs or {})))


def _plain(kind, spec, defaults=()):
    """A converter for a NamedTuple whose fields all have the batch shape (or are scalars)."""

    def convert(result, coords=None, dims=None, **inputs):
        fields = {k: getattr(result, k) for k in result._fields}
        shape = np.broadcast_shapes(*(_array(v).shape for v in fields.values()))
        return dataset(kind, fields, spec, shape=shape, coords=coords, dims=dims,
                       defaults=defaults, inputs=inputs)  # fmt: skip

    convert.__name__ = convert.__qualname__ = f"{kind}_to_xarray"
    convert.__doc__ = f"A `{kind}` as an `xarray.Dataset` (see `to_xarray`)."
    return convert


def _split(fields, name, parts):
    a = _array(fields.pop(name))
    fields.update({f"{name}_{p}": a[..., i] for i, p in enumerate(parts)})
