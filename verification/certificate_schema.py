"""The certificate JSON's structure and its content digest, checked whenever a certificate is read.

``validate_certificate_dict(d)`` checks every key of the mapping ``Certificate.to_dict`` writes (a
missing or mistyped key is named, e.g. ``checks[3].value``) and what the numbers must satisfy: a
check marked passed must pass by its own value, threshold and relation, a radius is >= 0 or inf
(never NaN), P is square, symmetric, of the size of ``xi_hat_slice`` and, when every check passed,
positive definite.

``field_digests(d)`` is the SHA-256 of every top-level field and of every check (by name);
``content_digest`` is the SHA-256 over those and the design hash. ``Certificate.to_dict`` stores
both under ``"digest"``; ``find_changed_field`` names the field an edit changed. The digest is not a
signature: it detects a certificate edited by hand or damaged, not a forger who recomputes it; the
checks above and ``ncskit certify --verify`` (re-running ``certify``) cover that case.
"""
from __future__ import annotations

import hashlib
import json
import math

import numpy as np

from .checks import compare

__all__ = ["validate_certificate_dict", "field_digests", "content_digest", "find_changed_field", "RELATIONS"]

RELATIONS = ("<", "<=", ">", ">=")
"""The relations a check may state."""

_NUMBER_WORDS = ("nan", "inf", "-inf")


def _canonical(value) -> bytes:
    return json.dumps(value, sort_keys=True, separators=(",", ":")).encode()


def _sha(value) -> str:
    return hashlib.sha256(_canonical(value)).hexdigest()


def field_digests(d: dict) -> dict:
    """SHA-256 of every top-level field but ``digest``, and of every check as ``checks/<name>``.

    Parameters
    ----------
    d : dict
        A certificate mapping.

    Returns
    -------
    dict
        Field name -> hex digest.

    Examples
    --------
    >>> sorted(field_digests({"alpha": 1.0, "checks": [{"name": "lmi"}]}))
    ['alpha', 'checks', 'checks/lmi']
    """
    out = {key: _sha(value) for key, value in d.items() if key != "digest"}
    for check in d.get("checks", []) if isinstance(d.get("checks"), list) else []:
        if isinstance(check, dict) and isinstance(check.get("name"), str):
            out[f"checks/{check['name']}"] = _sha(check)
    return out


def content_digest(d: dict) -> str:
    """SHA-256 over ``field_digests(d)`` and the design hash.

    Parameters
    ----------
    d : dict

    Returns
    -------
    str

    Examples
    --------
    >>> len(content_digest({"design_hash": "0" * 64}))
    64
    """
    return _sha({"design_hash": d.get("design_hash"), "fields": field_digests(d)})


def find_changed_field(d: dict) -> str | None:
    """The field whose digest differs from the one recorded in ``d["digest"]``, or None when none does.

    Parameters
    ----------
    d : dict
        A certificate mapping with ``digest = {"content": ..., "fields": {...}}``.

    Returns
    -------
    str or None
        A field name (``"radii"``, ``"checks/gain_condition"``, ...), ``"digest"`` when only the digest
        itself was changed, or None when the content matches.

    Examples
    --------
    >>> d = {"design_hash": "0" * 64, "alpha": 1.0}
    >>> d["digest"] = {"content": content_digest(d), "fields": field_digests(d)}
    >>> d["alpha"] = 2.0
    >>> find_changed_field(d)
    'alpha'
    """
    recorded = d.get("digest", {})
    now = field_digests(d)
    fields = recorded.get("fields", {}) if isinstance(recorded.get("fields"), dict) else {}
    checks_first = sorted(now, key=lambda k: (not k.startswith("checks/"), k))
    for key in checks_first:
        if fields.get(key) != now[key]:
            return key
    for key in fields:
        if key not in now:
            return key
    if recorded.get("content") != content_digest(d):
        return "digest"
    return None


class _Schema:
    """Collects the first structural problem, named by its path in the mapping."""

    def __init__(self, d):
        self.d = d

    def need(self, parent, key, kinds, path, optional=False):
        if not isinstance(parent, dict) or key not in parent:
            if optional:
                return None
            raise ValueError(f"certificate: missing {path!r}")
        value = parent[key]
        if not _is(value, kinds):
            raise ValueError(f"certificate: {path} = {_short(value)} must be {_kind_text(kinds)}")
        return value


def _is(value, kinds) -> bool:
    for kind in kinds:
        if kind == "number" and ((isinstance(value, (int, float)) and not isinstance(value, bool))
                                 or value in _NUMBER_WORDS):
            return True
        if kind == "int" and isinstance(value, int) and not isinstance(value, bool):
            return True
        if isinstance(kind, type) and isinstance(value, kind) and not (kind is int and isinstance(value, bool)):
            return True
    return False


def _kind_text(kinds) -> str:
    names = {str: "a string", bool: "true or false", list: "a list", dict: "a table", "number": "a number",
             "int": "an integer"}
    return " or ".join(names.get(k, str(k)) for k in kinds)


def _short(value) -> str:
    text = json.dumps(value) if not isinstance(value, float) else repr(value)
    return text if len(text) <= 60 else text[:60] + "..."


def _float(v) -> float:
    return float(v)


def validate_certificate_dict(d: dict, with_digest: bool = True) -> None:
    """Check the structure and the numbers of a certificate mapping; ``ValueError`` naming the first problem.

    Parameters
    ----------
    d : dict
        ``Certificate.to_dict()`` as read back from JSON.
    with_digest : bool
        Also require ``digest`` (the current format has it).

    Raises
    ------
    ValueError
        A missing or mistyped key, a check marked passed that fails by its own numbers, a NaN or
        negative radius, a P of the wrong shape, not symmetric or (when passed) not positive definite.

    Examples
    --------
    >>> validate_certificate_dict({"format": "ncskit-certificate/2"})
    Traceback (most recent call last):
    ...
    ValueError: certificate: missing 'design_hash'
    """
    s = _Schema(d)
    s.need(d, "design_hash", (str,), "design_hash")
    passed = s.need(d, "passed", (bool,), "passed")
    checks = s.need(d, "checks", (list,), "checks")
    if not checks:
        raise ValueError("certificate: checks = []: a certificate has at least one check")
    for i, c in enumerate(checks):
        where = f"checks[{i}]"
        if not isinstance(c, dict):
            raise ValueError(f"certificate: {where} = {_short(c)} must be a table")
        name = s.need(c, "name", (str,), f"{where}.name")
        where = f"checks[{i}] ({name})"
        ok = s.need(c, "passed", (bool,), f"{where}.passed")
        value = s.need(c, "value", ("number",), f"{where}.value")
        threshold = s.need(c, "threshold", ("number",), f"{where}.threshold")
        relation = s.need(c, "relation", (str,), f"{where}.relation", optional=True) or "<"
        if relation not in RELATIONS:
            raise ValueError(f"certificate: {where}.relation = {relation!r}: must be one of {RELATIONS}")
        for key in ("explanation", "equation"):
            s.need(c, key, (str,), f"{where}.{key}", optional=True)
        s.need(c, "data", (dict,), f"{where}.data", optional=True)
        if ok and not compare(_float(value), _float(threshold), relation):
            raise ValueError(f"certificate: {where}.passed = true disagrees with its numbers: value {value} "
                             f"{relation} threshold {threshold} does not hold")
    names = [c["name"] for c in checks]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise ValueError(f"certificate: check {dup!r} appears twice")
    if passed != all(c["passed"] for c in checks):
        raise ValueError("certificate: 'passed' disagrees with its checks")
    radii = s.need(d, "radii", (dict,), "radii")
    for key, v in radii.items():
        if not _is(v, ("number",)):
            raise ValueError(f"certificate: radii.{key} = {_short(v)} must be a number")
        r = _float(v)
        if math.isnan(r) or r < 0:
            raise ValueError(f"certificate: radii.{key} = {v}: a radius is >= 0 or inf, never NaN or negative")
    for key in ("alpha", "beta"):
        v = _float(s.need(d, key, ("number",), key))
        if math.isnan(v) or v < 0:
            raise ValueError(f"certificate: {key} = {v}: must be >= 0 (or inf), not NaN")
    lyap = s.need(d, "lyapunov", (dict,), "lyapunov")
    P = s.need(lyap, "P", (list,), "lyapunov.P")
    sl = s.need(lyap, "xi_hat_slice", (list,), "lyapunov.xi_hat_slice")
    if len(sl) != 2 or not all(_is(v, ("int",)) for v in sl) or not 0 <= sl[0] < sl[1]:
        raise ValueError(f"certificate: lyapunov.xi_hat_slice = {_short(sl)}: need [start, stop] with "
                         "0 <= start < stop")
    k = sl[1] - sl[0]
    if len(P) != k or not all(isinstance(row, list) and len(row) == k and all(_is(v, ("number",)) for v in row)
                              for row in P):
        raise ValueError(f"certificate: lyapunov.P must be a {k} x {k} matrix of numbers (xi_hat_slice "
                         f"{sl}), got {_short(P)}")
    Pm = np.array([[_float(v) for v in row] for row in P])
    if passed:
        if not np.all(np.isfinite(Pm)) or not np.allclose(Pm, Pm.T, rtol=1e-9, atol=0.0):
            raise ValueError("certificate: lyapunov.P must be finite and symmetric")
        if np.linalg.eigvalsh(0.5 * (Pm + Pm.T)).min() <= 0:
            raise ValueError("certificate: lyapunov.P is not positive definite")
    s.need(d, "constants", (dict,), "constants", optional=True)
    s.need(d, "wall_time", ("number",), "wall_time", optional=True)
    if with_digest:
        dg = s.need(d, "digest", (dict,), "digest")
        s.need(dg, "content", (str,), "digest.content")
        s.need(dg, "fields", (dict,), "digest.fields")
