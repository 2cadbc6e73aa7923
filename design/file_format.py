"""Versions of the design-file format and the conversion of older files.

``ncskit-design/2`` (written by ``save_design``) changed these names of ``ncskit-design/1``:

=========================  ===========================  ==============================================
ncskit-design/1            ncskit-design/2              why
=========================  ===========================  ==============================================
``[model] poles``          ``[companion] poles``        the poles of the companion matrix A_s (eq. 3),
                                                        not a model of the plant
``predictor.substeps = q`` ``predictor.block = M / q``  the samples per rollout block (M = 2T/h, the
                                                        horizon), not RK4 sub-steps (those are
                                                        ``timing.rk4_substeps``)
``adaptation.radius``      ``adaptation.rho``           the projection radius rho, not a certified
                                                        radius nor ``scenario.initial_radius``
(none)                     ``timing.startup``           ``"hold"`` by default in ``/2``; a ``/1`` file
                                                        gets ``"fill"``, its behaviour
=========================  ===========================  ==============================================

A ``/1`` file is read converted and with a one-line ``DesignFormatWarning``; it runs as before.

``[plant]`` gained optional keys within ``/2``: ``source`` (a plant builder, ``"file.py:name"`` relative to the
design file or ``"package.module:name"``), or ``f``, ``g``, ``g_d``, ``g0`` and ``g_sign`` (the plant as
expressions, ``ncskit.design.expression``); see ``ncskit.design.plant_source``. A file without them is read and
written exactly as before, so the shipped designs and their hashes are unchanged.

A design file may also hold tables that a command reads and the design does not (``COMMAND_SECTIONS``: the
search bounds of ``ncskit synthesize``); loading the design skips them, so they change neither the design nor
its hash.
"""
from __future__ import annotations

import warnings

__all__ = ["DESIGN_FORMAT", "READABLE_FORMATS", "COMMAND_SECTIONS", "DesignFormatWarning", "upgrade_design_dict", "rename_section",
           "renamed_hint"]

DESIGN_FORMAT = "ncskit-design/2"
"""The format ``save_design`` writes."""

_FORMAT_1 = "ncskit-design/1"
READABLE_FORMATS = (_FORMAT_1, DESIGN_FORMAT)
"""Every format ``load_design`` reads."""

COMMAND_SECTIONS = ("synthesize",)
"""Tables of a design file that belong to a command, not to the design (``load_design`` skips them)."""

_SECTION_RENAMES = {"model": "companion"}
_KEY_RENAMES = {"adaptation": {"radius": "rho"}}
_FORMAT_1_DEFAULT_SUBSTEPS = 20
"""``predictor.substeps`` of a ``/1`` file that does not give it."""
_REPLACED_KEYS = {"predictor": {"substeps": "predictor.block = M / substeps (samples per block)",
                                "blocks": "predictor.block = M / blocks (samples per block)"}}
"""Keys with no one-to-one new name: what replaces them, for the "unknown key" message."""


class DesignFormatWarning(UserWarning):
    """A design in an older format was read and converted to the current one.

    Examples
    --------
    >>> import warnings
    >>> warnings.simplefilter("error", DesignFormatWarning)  # make old files an error
    >>> warnings.resetwarnings()
    """


def rename_section(section: str, table) -> tuple[str, object, list[str]]:
    """One section with its ``ncskit-design/1`` names replaced by the current ones.

    Parameters
    ----------
    section : str
        Section name (old or new).
    table : dict or object
        The section's table; anything else is returned unchanged (``Design.from_dict`` rejects it).

    Returns
    -------
    (str, dict, list of str)
        The current section name, the table with current keys, and one ``"old -> new"`` entry per
        rename made.

    Examples
    --------
    >>> rename_section("adaptation", {"gamma": 1.0, "radius": 5.0})
    ('adaptation', {'gamma': 1.0, 'rho': 5.0}, ['adaptation.radius -> adaptation.rho'])
    """
    done = []
    if section in _SECTION_RENAMES:
        new = _SECTION_RENAMES[section]
        done.append(f"[{section}] -> [{new}]")
        section = new
    keys = _KEY_RENAMES.get(section, {})
    if isinstance(table, dict) and set(table) & set(keys):
        out = {}
        for key, value in table.items():
            new_key = keys.get(key, key)
            if new_key != key:
                if new_key in table:
                    raise ValueError(f"[{section}] gives both {key} (the ncskit-design/1 name) and {new_key}")
                done.append(f"{section}.{key} -> {section}.{new_key}")
            out[new_key] = value
        table = out
    return section, table, done


def upgrade_design_dict(data: dict, source: str = "design") -> dict:
    """A design dict with its ``format`` checked and removed, converted to the current names.

    Parameters
    ----------
    data : dict
        TOML-shaped design ``{"format": ..., "plant": {...}, ...}``. Without ``format`` it is taken as
        current.
    source : str
        What to call the design in messages (a file name).

    Returns
    -------
    dict
        The sections, with current names.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     upgraded = upgrade_design_dict({"format": "ncskit-design/1", "model": {"poles": [-1.0]}})
    >>> upgraded, caught[0].category.__name__
    ({'companion': {'poles': [-1.0]}}, 'DesignFormatWarning')
    """
    data = dict(data)
    fmt = data.pop("format", None)
    if fmt is not None and fmt not in READABLE_FORMATS:
        raise ValueError(f"{source}: format = {fmt!r}, this ncskit reads {' and '.join(map(repr, READABLE_FORMATS))}")
    if fmt != _FORMAT_1:  # the current format (a dict without format is taken as current)
        return data
    out, done = {}, []
    for section, table in data.items():
        new, table, renamed = rename_section(section, table)
        if new in out or (new != section and new in data):
            raise ValueError(f"{source}: gives both [{section}] (the ncskit-design/1 name) and [{new}]")
        out[new] = table
        done += renamed
    done += _convert_format_1(out, source)
    # reported at the design file itself (line 0: no source line follows), so the notice is one line
    warnings.warn_explicit(f"read {_FORMAT_1} as {DESIGN_FORMAT} ({', '.join(done) or 'no renamed names'}); "
                           f"save_design writes the new format", DesignFormatWarning, source, 0)
    return out


def _convert_format_1(data: dict, source: str) -> list[str]:
    """The ``/1`` settings without a new name, converted in place: substeps -> block, startup = "fill"."""
    done = []
    timing, predictor = data.get("timing"), data.get("predictor")
    if isinstance(timing, dict) and "startup" not in timing:
        data["timing"] = {**timing, "startup": "fill"}
        done.append('timing.startup = "fill"')
    if isinstance(predictor, dict) and "block" not in predictor and isinstance(timing, dict):
        q = predictor.get("substeps", _FORMAT_1_DEFAULT_SUBSTEPS)
        try:
            M = 2 * int(round(float(timing["T"]) / float(timing["h"])))
        except (KeyError, TypeError, ValueError, ZeroDivisionError):
            return done  # Design.from_dict reports the timing
        if isinstance(q, bool) or not isinstance(q, int) or q < 1 or (M > 0 and M % q):
            raise ValueError(f"{source}: predictor.substeps = {q!r}: must be an integer >= 1 dividing the horizon "
                             f"2T/h = {M} samples")
        block = M // q if M > 0 else 1
        data["predictor"] = {**{k: v for k, v in predictor.items() if k != "substeps"}, "block": block}
        done.append(f"predictor.substeps = {q} -> predictor.block = {block}")
    return done


def renamed_hint(names, section: str | None = None) -> str:
    """The part of an "unknown name" message that says which of ``names`` were renamed, and to what.

    Parameters
    ----------
    names : iterable of str
        Unknown section names (``section`` None) or unknown keys of ``section``.
    section : str, optional
        The section the keys belong to.

    Returns
    -------
    str
        ``" (ncskit-design/2 renamed ...)"``, or ``""`` when none of them was renamed.

    Examples
    --------
    >>> renamed_hint(["model"])
    ' (ncskit-design/2 renamed [model] to [companion])'
    """
    if section is None:
        done = [f"[{name}] to [{_SECTION_RENAMES[name]}]" for name in names if name in _SECTION_RENAMES]
    else:
        keys = _KEY_RENAMES.get(section, {})
        done = [f"{section}.{name} to {section}.{keys[name]}" for name in names if name in keys]
        replaced = _REPLACED_KEYS.get(section, {})
        done += [f"{section}.{name} to {replaced[name]}" for name in names if name in replaced]
    return f" ({DESIGN_FORMAT} renamed {', '.join(done)})" if done else ""
