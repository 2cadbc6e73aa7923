"""The certificate digest: which verified design the exported gains belong to, and its certified radii.

``certificate_digest(design, certificate)`` reads a ``Certificate`` (``ncskit.verification``), a
certificate JSON file, or computes one with ``certify``; it refuses a certificate of another
design. The digest goes into the exported header as ``NCS_CERT_*`` constants.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ncskit.verification.certificate import ERROR_RADII as RADII
from ncskit.verification import Certificate, certify

__all__ = ["CertificateDigest", "certificate_digest"]


@dataclass(frozen=True)
class CertificateDigest:
    """What the C header records about the certificate.

    Parameters
    ----------
    present : bool
        False when no certificate was given and none was computed.
    design_hash : str
        Hash of the certified design (equal to the exported design's hash when present).
    passed : bool
        Whether every check of the certificate passed.
    radii : dict
        Certified radii by name (at least the names of ``RADII`` when present); inf = no bound.
    source : str
        Where the digest came from (for the header comment).

    Examples
    --------
    >>> CertificateDigest(False, source="certification skipped").present
    False
    """

    present: bool
    design_hash: str = ""
    passed: bool = False
    radii: dict = field(default_factory=dict)
    source: str = "none"

    def c_radii(self) -> dict:
        """The radii the header defines: ``RADII`` first, then any other in name order; inf when absent.

        Returns
        -------
        dict
            Radius name -> value (``math.inf`` for every radius when no certificate is present).

        Examples
        --------
        >>> CertificateDigest(False).c_radii()
        {'observer': inf, 'prediction': inf, 'tracking': inf}
        """
        radii = dict(self.radii) if self.present else {}
        keys = list(RADII) + sorted(k for k in radii if k not in RADII)
        return {key: radii.get(key, math.inf) for key in keys}


def _digest_from_mapping(data: dict, source: str) -> CertificateDigest:
    """A digest from ``Certificate.digest()``'s mapping (design_hash, passed, radii)."""
    missing = [key for key in ("design_hash", "passed", "radii") if key not in data]
    if missing:
        raise ValueError(f"certificate ({source}): no {missing[0]!r}")
    radii = {str(k): float(v) for k, v in dict(data["radii"]).items()}
    return CertificateDigest(True, str(data["design_hash"]), bool(data["passed"]), radii, source)


def _load_certificate_file(path: Path, design) -> Certificate:
    # every structural problem, a changed field and another design's hash are one ValueError
    return Certificate.load(path, design=design)


def certificate_digest(design, certificate=None, compute: bool = True) -> CertificateDigest:
    """The certificate digest for ``design``.

    Parameters
    ----------
    design : Design
        The design being exported.
    certificate : Certificate, CertificateDigest, dict, str, Path or None
        A certificate object (anything with ``digest()`` returning ``design_hash``, ``passed`` and
        ``radii``, or with those attributes), a mapping of the same, or the path of a certificate JSON
        file (``Certificate.to_json``). ``None``: compute one with ``ncskit.verification.certify`` when
        ``compute``.
    compute : bool
        Whether to run ``certify(design)`` when no certificate is given.

    Returns
    -------
    CertificateDigest
        ``present=False`` when there is no certificate.

    Raises
    ------
    ValueError
        When the certificate belongs to another design (its ``design_hash`` differs), lacks a radius of
        ``RADII``, the file is unreadable, or ``certify`` failed.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> certificate_digest(pendulum_design(), compute=False).source
    'certification skipped'
    """
    source = "given Certificate object"
    if certificate is None:
        if not compute:
            return CertificateDigest(False, source="certification skipped")
        try:
            certificate = certify(design)
        except ValueError:
            raise
        except Exception as exc:  # a solver failure: say what to do instead of a traceback
            raise ValueError(f"ncskit.verification.certify failed ({type(exc).__name__}: {exc}); pass a certificate "
                             "file (--certificate FILE) or export without one (--no-certify)") from exc
        source = "computed by ncskit.verification.certify at export"
    elif isinstance(certificate, (str, Path)):
        path = Path(certificate)
        certificate = _load_certificate_file(path, design)
        source = f"file {path.name}"
    if isinstance(certificate, CertificateDigest):
        digest = certificate
    elif isinstance(certificate, dict):
        digest = _digest_from_mapping(certificate, "dict")
    else:
        raw = certificate.digest() if hasattr(certificate, "digest") else {
            "design_hash": certificate.design_hash, "passed": certificate.passed, "radii": certificate.radii}
        digest = _digest_from_mapping(dict(raw), source)
    if digest.design_hash != design.hash:
        raise ValueError(
            f"certificate is for design {digest.design_hash[:12]}..., not for this design {design.hash[:12]}...; "
            "refusing to export gains with another design's certificate"
        )
    for key in RADII:
        if key not in digest.radii:
            raise ValueError(f"certificate ({digest.source}): radii lack {key!r} (have {sorted(digest.radii)!r})")
    return CertificateDigest(True, digest.design_hash, digest.passed, digest.radii, source)

