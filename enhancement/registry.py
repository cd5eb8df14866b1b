"""The one registry of enhancement methods (EN levels).

A method is a pure function ``func(image, **params) -> image``: it takes an H×W×3 array (uint8,
uint16 or float) and returns float32 in [0, 1], H×W×3, or H×W for single-band methods. Its keyword
parameters, with their defaults, are the parameters a study may set for that level
(``ACE: {alpha: 8}``); the study loader reads them from the signature, so a misspelt parameter is
caught before any work starts.

``version`` is part of every run id: bump it whenever a change to the code changes the output,
so that stale results are recomputed and never silently reused.

A method that needs a reference image of its set (HIST) declares ``uses_set_reference=True`` and
accepts a ``reference`` keyword; the runner picks the reference with ``select_reference``.

``Method.apply(image, params, reference=...)`` is the one way to call a method by name (unknown
keys rejected, the reference passed only where it is used); ``Method.validate(params)`` checks
names and values up front. Both raise ValueError whose text starts with the parameter's name.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any, Callable

from doe.core.errors import check_parameter_names, did_you_mean


@dataclass(frozen=True)
class Method:
    name: str
    func: Callable[..., Any]
    version: str
    single_band: bool = False
    uses_set_reference: bool = False
    summary: str = ""
    select_reference: Callable[..., int] | None = None
    # False for methods cheaper to recompute than to read back from the runner's cache
    cacheable: bool = True
    # checks the values of params without an image, for methods whose values depend on the
    # real image (a box inside it) and so cannot be tried on the tiny one `validate` uses
    check: Callable[[dict], None] | None = None

    def defaults(self) -> dict[str, Any]:
        """Keyword parameters a study may set, with their defaults (``reference`` excluded)."""
        params = inspect.signature(self.func).parameters.values()
        return {p.name: p.default for p in params
                if p.kind == p.KEYWORD_ONLY and p.name != "reference"}

    def resolve(self, params: dict[str, Any] | None) -> dict[str, Any]:
        """Defaults overlaid by the study's parameters: what the run id is built from."""
        return {**self.defaults(), **(params or {})}

    def check_params(self, params: dict[str, Any] | None) -> None:
        """Raise ValueError, naming the key, for a parameter this method does not take."""
        check_parameter_names(self.name, params, self.defaults())

    def validate(self, params: dict[str, Any] | None) -> None:
        """Check names and values of `params` before any real work: unknown keys, then the
        method's own checks, run on a tiny grey image (milliseconds). Raises ValueError."""
        import numpy as np

        self.check_params(params)
        if self.check is not None:
            self.check(params or {})
            return
        self.apply(np.full((4, 4, 3), 0.5, dtype=np.float32), params)

    def apply(self, image, params: dict[str, Any] | None = None, *, reference=None):
        """Run the method on `image` with `params` (and the set's `reference` if it takes one)."""
        self.check_params(params)
        extra = {"reference": reference} if self.uses_set_reference else {}
        return self.func(image, **(params or {}), **extra)


METHODS: dict[str, Method] = {}


def register(name: str, *, version: str, single_band: bool = False,
             uses_set_reference: bool = False, select_reference=None, cacheable: bool = True,
             check=None):
    """Decorator that adds a method to the registry under its EN level name."""

    def wrap(func):
        doc = (func.__doc__ or "").strip().splitlines()
        METHODS[name] = Method(name=name, func=func, version=version, single_band=single_band,
                               uses_set_reference=uses_set_reference,
                               summary=doc[0] if doc else "", select_reference=select_reference,
                               cacheable=cacheable, check=check)
        return func

    return wrap


def get_method(name: str) -> Method:
    try:
        return METHODS[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r}{did_you_mean(name, METHODS)}") from None
