"""Deprecated names, optax's way: each old name stays one release and warns when used.

A renamed function keeps its old name as a function that emits `DeprecationWarning`
and calls the new one (`deprecated_function`); a renamed class keeps its old name as a
module attribute that warns when read (`deprecated_attributes`, a module ``__getattr__``).
No old name is a silent alias.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Mapping


def _message(old: str, new: str, how: str = "") -> str:
    return f"{old} is deprecated and will be removed in the next release; use {new}{how}."


def deprecated_function(new: Callable, old: str, new_name: str, how: str = "") -> Callable:
    """A function named ``old`` that warns (`DeprecationWarning`) and calls ``new``.

    Examples
    --------
    >>> import warnings
    >>> f = deprecated_function(abs, "old_abs", "abs")
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     f(-2), w[0].category.__name__
    (2, 'DeprecationWarning')
    """

    @functools.wraps(new)
    def wrapper(*args, **kwargs):
        warnings.warn(_message(old, new_name, how), DeprecationWarning, stacklevel=2)
        return new(*args, **kwargs)

    wrapper.__name__ = wrapper.__qualname__ = old.rsplit(".", 1)[-1]
    wrapper.__doc__ = f"Deprecated: {_message(old, new_name, how)}"
    del wrapper.__wrapped__  # so that inspect and the docs show this stub, not the new function
    return wrapper


def deprecated_attributes(module: str, names: Mapping[str, tuple[Callable[[], object], str]]):
    """A module ``__getattr__`` that returns ``names[old][0]()`` with a `DeprecationWarning`.

    ``names`` maps each old attribute to (a callable giving the new object, its new
    name). Any other missing attribute raises AttributeError as usual.

    Examples
    --------
    >>> import warnings
    >>> getattr_ = deprecated_attributes("m", {"Old": (lambda: int, "m.New")})
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     getattr_("Old"), w[0].category.__name__
    (<class 'int'>, 'DeprecationWarning')
    """

    def __getattr__(name: str):
        if name in names:
            get, new_name = names[name]
            warnings.warn(_message(f"{module}.{name}", new_name), DeprecationWarning, stacklevel=2)
            return get()
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__
