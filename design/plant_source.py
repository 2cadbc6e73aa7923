"""Where a design's plant comes from: the registry, a builder in a Python file or module, or expressions.

A ``[plant]`` section names its plant in one of three ways:

- ``name = "pendulum"`` alone: a plant registered with ``register_plant`` (the shipped ones);
- ``source = "arm.py:arm"`` (a Python file, relative to the design file) or ``source = "package.module:arm"``
  (an importable module), the convention of entry points. The object named is a *builder*: called with the
  parameters of ``[plant.params]`` (a dict), it returns ``dict(f=..., g=..., g_d=..., g_sign=..., g0=...)``
  where f, g, g_d are functions of a CasADi state column ``x`` (``x[0]`` is x1) returning a scalar expression,
  g_sign is the known sign of g (+1 or -1) and g0 > 0 a lower bound of |g| on Omega. A builder with a
  ``defaults`` attribute (a dict) gives every parameter it reads with its default; the design may then
  override only those;
- ``f = "..."``, ``g = "..."``, ``g_d = "..."`` with ``g0 = ...`` (and ``g_sign``, default +1): expressions over
  ``x1..xn`` and the parameters of ``[plant.params]`` (``ncskit.design.expression``).

``positive = [...]`` and ``nonnegative = [...]`` in ``[plant]`` name parameters that must be > 0 and >= 0; a
builder may declare the same as attributes (``arm.positive = ("J", "l")``). Either way a value of the wrong
sign is refused by name before f and g are built, as the shipped plants refuse a length of 0.

``name`` is always given; for a builder or expressions it is only the plant's label.
"""
from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from pathlib import Path

from .expression import parse_expression
from .plant import Box, Plant, require_params
from .plant_registry import build_plant

__all__ = ["plant_from_settings", "load_builder", "resolve_source", "relative_source", "is_file_source",
           "check_plant_keys", "EXPRESSION_KEYS"]

EXPRESSION_KEYS = ("f", "g", "g_d")
"""The ``[plant]`` keys holding expressions, in the order of ``Plant``'s functions."""

_MODULES: dict[tuple[str, int], object] = {}  # a plant file is executed once per (path, modification time)


def is_file_source(spec: str) -> bool:
    """Whether a ``plant.source`` names a Python file (``path/to/file.py:name``) rather than a module.

    Parameters
    ----------
    spec : str
        The value of ``plant.source``.

    Returns
    -------
    bool

    Examples
    --------
    >>> is_file_source("arm.py:arm"), is_file_source("mypkg.plants:arm")
    (True, False)
    """
    return spec.rpartition(":")[0].endswith(".py")


def _split(spec: str) -> tuple[str, str]:
    where, _, attr = spec.rpartition(":")
    if not where or not attr or not attr.isidentifier():
        raise ValueError(f"plant.source = {spec!r}: need 'file.py:name' or 'package.module:name'")
    return where, attr


def resolve_source(spec: str, base_dir) -> str:
    """``plant.source`` with a relative file path made absolute against ``base_dir`` (modules unchanged).

    Parameters
    ----------
    spec : str
        The value of ``plant.source``.
    base_dir : str or Path
        The directory of the design file.

    Returns
    -------
    str

    Examples
    --------
    >>> import os
    >>> resolve_source("arm.py:arm", "designs") == os.path.abspath("designs/arm.py") + ":arm"
    True
    """
    where, attr = _split(spec)
    if not is_file_source(spec) or os.path.isabs(where):
        return spec
    return f"{os.path.normpath(os.path.join(os.path.abspath(base_dir), where))}:{attr}"


def relative_source(spec: str, base_dir) -> str:
    """``plant.source`` with its file path written relative to ``base_dir`` (where a design file is saved).

    Parameters
    ----------
    spec : str
        The value of ``plant.source`` (absolute after loading).
    base_dir : str or Path
        The directory of the design file being written.

    Returns
    -------
    str

    Examples
    --------
    >>> relative_source(resolve_source("arm.py:arm", "designs"), "designs/out")
    '../arm.py:arm'
    """
    where, attr = _split(spec)
    if not is_file_source(spec):
        return spec
    rel = os.path.relpath(os.path.abspath(where), os.path.abspath(base_dir))
    return f"{Path(rel).as_posix()}:{attr}"


def load_builder(spec: str):
    """The builder named by ``plant.source`` (its file is executed once per modification).

    Parameters
    ----------
    spec : str
        ``"/abs/path/file.py:name"`` (see ``resolve_source``) or ``"package.module:name"``.

    Returns
    -------
    callable
        ``builder(params) -> dict(f, g, g_d, g_sign, g0)``.

    Examples
    --------
    >>> load_builder("ncskit.design.expression:parse_expression").__name__
    'parse_expression'
    """
    where, attr = _split(spec)
    if is_file_source(spec):
        path = Path(where)
        if not path.is_file():
            raise ValueError(f"plant.source = {spec!r}: no such file {str(path)!r}")
        key = (str(path), path.stat().st_mtime_ns)
        if key not in _MODULES:
            mod_spec = importlib.util.spec_from_file_location(f"ncskit_plant_{abs(hash(key))}", path)
            module = importlib.util.module_from_spec(mod_spec)
            try:
                mod_spec.loader.exec_module(module)
            except Exception as exc:  # the user's file: report its error in one line
                raise ValueError(f"plant.source = {spec!r}: running {path.name} failed: "
                                 f"{type(exc).__name__}: {exc}") from None
            _MODULES[key] = module
        module = _MODULES[key]
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as exc:
            raise ValueError(f"plant.source = {spec!r}: cannot import {where!r} ({exc})") from None
    builder = getattr(module, attr, None)
    if not callable(builder):
        raise ValueError(f"plant.source = {spec!r}: {where} defines no callable {attr!r}")
    return builder


def _from_builder(ps) -> Plant:
    builder = load_builder(ps.source)
    defaults = getattr(builder, "defaults", None)
    params = dict(ps.params)
    if isinstance(defaults, dict):
        unknown = set(params) - set(defaults)
        if unknown:
            raise ValueError(f"plant.params: unknown parameter(s) {sorted(unknown)!r} for {ps.source!r}; "
                             f"known: {sorted(defaults)!r}")
        params = {**defaults, **params}
    _check_signs(ps, params, builder)
    try:
        parts = builder(dict(params))
    except Exception as exc:  # the user's code: one line naming it
        raise ValueError(f"plant.source = {ps.source!r}: the builder failed: {type(exc).__name__}: {exc}") from None
    need = {"f", "g", "g_d", "g_sign", "g0"}
    if not isinstance(parts, dict) or set(parts) != need:
        got = sorted(parts) if isinstance(parts, dict) else type(parts).__name__
        raise ValueError(f"plant.source = {ps.source!r}: the builder must return a dict with keys "
                         f"{sorted(need)!r}, got {got!r}")
    return _plant(ps, params, **parts)


def _check_signs(ps, params: dict, builder=None) -> None:
    """The parameters declared positive or non-negative (by the design or the builder) have their signs."""
    by_design = {key: list(getattr(ps, key)) for key in ("positive", "nonnegative")}
    by_builder = {key: getattr(builder, key, ()) for key in ("positive", "nonnegative")}
    for key, names in by_builder.items():
        if isinstance(names, str) or not isinstance(names, (list, tuple)) or not all(isinstance(v, str) for v in names):
            raise ValueError(f"plant.source = {ps.source!r}: its attribute {key} = {names!r} must be a tuple of "
                             f"parameter names")
    for where, declared in (("plant", by_design), ("plant.source", by_builder)):
        for key, names in declared.items():
            unknown = [v for v in names if v not in params]
            if unknown:
                raise ValueError(f"{where}.{key} = {list(names)!r}: {unknown[0]!r} is not a parameter of the plant "
                                 f"(known: {sorted(params)!r})")
    require_params(params, by_design["positive"], by_design["nonnegative"], why="declared in [plant]")
    require_params(params, by_builder["positive"], by_builder["nonnegative"], why=f"declared by {ps.source}")


def _plant(ps, params, **parts) -> Plant:
    return Plant(name=ps.name, n=len(ps.omega_lo), omega=Box(tuple(ps.omega_lo), tuple(ps.omega_hi)),
                 u_max=ps.u_max, b_d=ps.b_d, params=params, **parts)


def plant_from_settings(ps) -> Plant:
    """The plant of a ``[plant]`` section: registered, built by ``source``, or from expressions.

    Parameters
    ----------
    ps : PlantSettings
        The section (a ``source`` file path must be absolute: ``resolve_source``).

    Returns
    -------
    Plant

    Examples
    --------
    >>> from ncskit.design import PlantSettings
    >>> ps = PlantSettings("duffing", 10.0, 0.1, (-1.5, -3.0), (1.5, 3.0), params={"eps": 0.8},
    ...                    f="-0.2*x2 - x1 - eps*x1^3", g="1 + 0.4*sin(x1)^2", g_d="1.5", g0=1.0)
    >>> plant = plant_from_settings(ps)
    >>> float(plant.f_function()([1.0, 0.0])), float(plant.g_function()([0.0, 0.0]))
    (-1.8, 1.0)
    """
    if ps.source:
        return _from_builder(ps)
    if ps.f:
        n = len(ps.omega_lo)
        _check_signs(ps, dict(ps.params))
        funcs = {key: parse_expression(getattr(ps, key), n, ps.params, f"plant.{key}") for key in EXPRESSION_KEYS}
        return _plant(ps, dict(ps.params), g_sign=ps.g_sign, g0=ps.g0, **funcs)
    plant = build_plant(ps.name, ps.params, ps.u_max, ps.b_d, ps.omega_lo, ps.omega_hi)
    _check_signs(ps, dict(plant.params))
    return plant


def check_plant_keys(ps) -> None:
    """Which way of naming the plant a ``[plant]`` section uses must be unambiguous (``ValueError`` if not).

    Parameters
    ----------
    ps : PlantSettings

    Examples
    --------
    >>> from ncskit.design import PlantSettings
    >>> PlantSettings("x", 1.0, 0.0, (-1.0,), (1.0,), f="-x1")
    Traceback (most recent call last):
    ...
    ValueError: [plant] f = '-x1': needs g, g_d and g0 as well
    """
    if ps.source and (ps.f or ps.g or ps.g_d or ps.g0 is not None):
        raise ValueError(f"[plant] source = {ps.source!r}: give either source or the expressions f, g, g_d, "
                         f"g0 (the builder returns those), not both")
    if ps.source and not isinstance(ps.source, str):
        raise ValueError(f"plant.source = {ps.source!r}: must be a string 'file.py:name' or 'module:name'")
    if ps.source:
        _split(ps.source)
    given = [k for k in ("f", "g", "g_d") if getattr(ps, k)]
    if given and (len(given) < 3 or ps.g0 is None):
        missing = [k for k in ("f", "g", "g_d") if not getattr(ps, k)] + (["g0"] if ps.g0 is None else [])
        first = given[0]
        raise ValueError(f"[plant] {first} = {getattr(ps, first)!r}: needs {', '.join(missing[:-1])}"
                         f"{' and ' if len(missing) > 1 else ''}{missing[-1]} as well")
    if not given and not ps.source and ps.g0 is not None:
        raise ValueError(f"plant.g0 = {ps.g0!r}: only for a plant given by expressions f, g, g_d")
    if not given and ps.g_sign != 1:
        raise ValueError(f"plant.g_sign = {ps.g_sign!r}: only for a plant given by expressions f, g, g_d")
