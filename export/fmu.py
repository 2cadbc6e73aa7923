"""The controller as an FMI 2.0 co-simulation FMU, built from the same generated C as ``export_c``.

``export_fmu(design, "ctrl.fmu")`` writes a zip archive:

- ``modelDescription.xml``: inputs ``y_m``, ``ref0`` ... ``ref<n>`` (the reference vector
  y_d, y_d', ..., y_d^(n)) and ``valid``; outputs ``u``, ``x_p1`` ... ``x_p<n>`` (the prediction),
  ``status`` (the ``ncs_step`` status code) and ``steps``; the design constants and the certificate
  digest as parameters fixed at export (``fmu_variables``), and the digest in the description;
- ``sources/``: ``fmu.c`` (the FMI functions over the allocation-free wrapper, template
  ``fmu.c.in``), the wrapper and CasADi's controller, and the FMI 2.0 headers (2-clause BSD, Modelica
  Association);
- ``binaries/linux64/<model identifier>.so``: those sources compiled with the build machine's C
  compiler (``cc``; ``-fno-math-errno -ffp-contract=off`` on CasADi's file, as the export's Makefile).

One ``fmi2DoStep(t, h)`` with h = the design's sampling period is one controller step with the
inputs set before it; the output ``u`` after it is the control computed at t (see ``fmu.c``).
"""
from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import casadi as ca

from ncskit.design.predictors import rollout_blocks

from .c_export import export_c, measurement_range
from .c_syntax import c_string
from .digest import CertificateDigest, certificate_digest
from .prefix import DEFAULT_PREFIX, apply_prefix, validate_prefix
from .render import render_template

__all__ = ["FMU_TEMPLATES", "FMI_HEADERS", "FmuVariable", "FmuResult", "fmu_variables", "export_fmu",
           "model_identifier"]

FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
"""The FMI 2.0 standard headers the FMU's sources include."""

FMU_TEMPLATES = {"fmu.c": "fmu.c.in", "modelDescription.xml": "modelDescription.xml.in",
                 **{name: f"{name}.in" for name in FMI_HEADERS}}
"""FMU file -> template."""

_SOURCES = ("fmu.c", "ncs_controller.c", "controller.c")
_HEADERS = ("ncs_controller.h", "controller.h") + FMI_HEADERS
_GENERATED_CFLAGS = ("-fno-math-errno", "-ffp-contract=off")  # as the export's Makefile, for CasADi's file
_CFLAGS = ("-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra")


@dataclass(frozen=True)
class FmuVariable:
    """One scalar variable of the FMU.

    Parameters
    ----------
    name : str
    kind : {"Real", "Integer", "Boolean", "String"}
    vr : int
        Value reference (per kind).
    causality : {"input", "output", "parameter"}
    start : object
        Start value (a parameter's fixed value).
    description : str

    Examples
    --------
    >>> FmuVariable("u", "Real", 3, "output", 0.0, "control").xml().split()[1]
    'name="u"'
    """

    name: str
    kind: str
    vr: int
    causality: str
    start: object
    description: str

    def xml_start(self) -> str:
        """The ``start`` attribute's text.

        Returns
        -------
        str
            ``true``/``false`` for a Boolean, ``INF``/``-INF`` or the shortest round-trip decimal for a Real.

        Examples
        --------
        >>> FmuVariable("u", "Real", 0, "output", float("inf"), "control").xml_start()
        'INF'
        """
        if self.kind == "Boolean":
            return "true" if self.start else "false"
        if self.kind == "Real":
            v = float(self.start)
            return "INF" if v == math.inf else "-INF" if v == -math.inf else repr(v)
        return str(self.start)

    def xml(self) -> str:
        """The ``<ScalarVariable>`` element.

        Returns
        -------
        str
        """
        variability = "fixed" if self.causality == "parameter" else "discrete"
        initial = ' initial="exact"' if self.causality in ("output", "parameter") else ""
        if self.kind == "String":
            variability = "fixed"
        return (f'    <ScalarVariable name={quoteattr(self.name)} valueReference="{self.vr}" '
                f'causality="{self.causality}" variability="{variability}"{initial} '
                f'description={quoteattr(self.description)}>\n'
                f'      <{self.kind} start={quoteattr(self.xml_start())}/>\n    </ScalarVariable>')


def model_identifier(prefix: str = DEFAULT_PREFIX) -> str:
    """The FMU's model identifier (the shared library's name): ``<prefix>_controller``.

    Parameters
    ----------
    prefix : str

    Returns
    -------
    str

    Examples
    --------
    >>> model_identifier("pend")
    'pend_controller'
    """
    return f"{validate_prefix(prefix)}_controller"


def fmu_variables(design, digest: CertificateDigest) -> list[FmuVariable]:
    """The FMU's variables: the inputs and outputs of a step, then the design constants and the digest.

    Parameters
    ----------
    design : Design
    digest : CertificateDigest

    Returns
    -------
    list of FmuVariable
        In ``modelDescription.xml`` order; value references count per kind from 0.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> [v.name for v in fmu_variables(pendulum_design(), CertificateDigest(False))[:6]]
    ['y_m', 'ref0', 'ref1', 'ref2', 'valid', 'u']
    """
    n = design.n
    counters = {"Real": 0, "Integer": 0, "Boolean": 0, "String": 0}
    out: list[FmuVariable] = []

    def add(name, kind, causality, start, description):
        out.append(FmuVariable(name, kind, counters[kind], causality, start, description))
        counters[kind] += 1

    y_lo, y_hi = measurement_range(design)
    add("y_m", "Real", "input", float(design.x0[0]),
        f"measurement y(t - T) received at this step; outside [{y_lo:g}, {y_hi:g}] it is rejected (status -6)")
    for i in range(n + 1):
        add(f"ref{i}", "Real", "input", 0.0, f"reference: derivative {i} of y_d at t")
    add("valid", "Boolean", "input", True, "false: the measurement was lost (the controller predicts open loop)")
    add("u", "Real", "output", 0.0, "control computed at this step (held on a rejected sample)")
    for i in range(n):
        add(f"x_p{i + 1}", "Real", "output", 0.0, f"predicted plant state x_p{i + 1} (the state T ahead)")
    add("status", "Integer", "output", 0, "ncs_step status: 0 ok, 1 dropped, < 0 rejected (state untouched)")
    add("steps", "Integer", "output", 0, "steps committed since the start")
    timing, ps, ctl, ad, ref = design.timing, design.plant_settings, design.controller, design.adaptation, \
        design.reference
    one_way = [("T", timing.sensor_delay, "one-way network delay [s]")] if timing.m_sc == timing.m_ca else []
    reals = [("h", timing.h, "sampling period [s]"), *one_way,
             ("T_sc", timing.sensor_delay, "sensor-to-controller delay [s]"),
             ("T_ca", timing.actuator_delay, "controller-to-actuator delay [s]"),
             ("u_max", ps.u_max, "actuator saturation |u| <= u_max"), ("b_d", ps.b_d, "disturbance bound"),
             ("y_min", y_lo, "certified measurement range: lower end (Omega's x1)"),
             ("y_max", y_hi, "certified measurement range: upper end (Omega's x1)"),
             ("k", ctl.k, "control gain k"), ("g_lo", ctl.g_lo, "g_hat clipped to [g_lo, g_d]"),
             ("gamma", ad.gamma, "adaptation gain"), ("sigma", ad.sigma, "sigma modification"),
             ("rho", ad.rho, "projection radius"), ("g_c", ad.g_c, "g_hat = g_c + W_g^T Phi"),
             ("ref_amplitude", ref.amplitude, "y_d = offset + A sin(omega t)"),
             ("ref_omega", ref.omega, "reference frequency [rad/s]"), ("ref_offset", ref.offset, "reference offset")]
    reals += [(f"L{i + 1}", v, "observer gain") for i, v in enumerate(design.output_injection)]
    reals += [(f"Lambda{i + 1}", v, "s = Lambda^T e_c") for i, v in enumerate(ctl.Lambda)]
    reals += [(f"omega_lo{i + 1}", v, "region Omega: lower corner") for i, v in enumerate(ps.omega_lo)]
    reals += [(f"omega_hi{i + 1}", v, "region Omega: upper corner") for i, v in enumerate(ps.omega_hi)]
    reals += [(f"cert_radius_{key}", v, f"certified radius {key!r} (INF: no bound)")
              for key, v in digest.c_radii().items()]
    for name, value, description in reals:
        add(name, "Real", "parameter", float(value), description)
    delays = [("m", timing.m_sc, "delay in samples, T = m h")] if timing.m_sc == timing.m_ca else []
    delays += [("m_sc", timing.m_sc, "sensor-to-controller delay in samples"),
               ("m_ca", timing.m_ca, "controller-to-actuator delay in samples")]
    for name, value, description in (("n", n, "plant order"), *delays,
                                     ("rk4_substeps", timing.rk4_substeps, "RK4 steps per sample"),
                                     ("basis_size", design.basis.size, "RBF centres"),
                                     ("predictor_blocks", rollout_blocks(design), "rollout blocks")):
        add(name, "Integer", "parameter", int(value), description)
    add("cert_present", "Boolean", "parameter", digest.present, "a certificate was available at export")
    add("cert_passed", "Boolean", "parameter", digest.present and digest.passed, "every check passed")
    add("design_hash", "String", "parameter", design.hash, "SHA-256 of the design (ncskit Design.hash)")
    add("cert_design_hash", "String", "parameter", digest.design_hash, "design hash the certificate is for")
    add("predictor", "String", "parameter", design.predictor.kind, "predictor kind")
    return out


@dataclass(frozen=True)
class FmuResult:
    """What ``export_fmu`` wrote.

    Parameters
    ----------
    path : Path
        The FMU file.
    model_identifier : str
    guid : str
    digest : CertificateDigest
    variables : tuple of FmuVariable

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> result = export_fmu(pendulum_design(), "controller.fmu", compute_certificate=False)  # doctest: +SKIP
    >>> result.model_identifier  # doctest: +SKIP
    'ncs_controller'
    """

    path: Path
    model_identifier: str
    guid: str
    digest: CertificateDigest
    variables: tuple


def _guid(design, digest: CertificateDigest, prefix: str) -> str:
    """A GUID that changes with the design, the certificate, ncskit, CasADi and the prefix."""
    key = "|".join([design.hash, repr(sorted(digest.c_radii().items())), str(digest.passed), digest.design_hash,
                    metadata.version("ncskit"), ca.__version__, prefix])
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "ncskit-fmu:" + key)) + "}"


def _description(design, digest: CertificateDigest) -> str:
    if digest.present:
        radii = ", ".join(f"{k} = {v:.6g}" for k, v in digest.radii.items())
        cert = (f"Certificate of design {digest.design_hash}: all checks passed: {'yes' if digest.passed else 'NO'}; "
                f"radii {radii} ({digest.source}).")
    else:
        cert = f"No certificate at export ({digest.source}): the cert_radius_* parameters are INF (no bound)."
    return (f"ncskit NN-observer networked controller of design {design.hash} (plant {design.plant_settings.name}, "
            f"predictor {design.predictor.kind}, h = {design.timing.h:g} s, {design.timing.delays_text}). {cert} "
            "One fmi2DoStep of h is one controller step with the inputs set before it; u is then the control of "
            "that step.")


def _fmu_c_values(design, variables, guid: str) -> dict:
    by = {}
    for v in variables:
        by.setdefault((v.kind, v.causality), []).append(v)
    names = {v.name: v for v in variables}
    params = {kind: by.get((kind, "parameter"), []) for kind in ("Real", "Integer", "Boolean", "String")}

    def first(kind):
        return params[kind][0].vr if params[kind] else 0

    from .c_syntax import c_number

    return {
        "DESIGN_HASH": design.hash, "GUID": guid,
        "VR_Y_M": names["y_m"].vr, "VR_REF0": names["ref0"].vr, "VR_U": names["u"].vr,
        "VR_X_P0": names["x_p1"].vr, "VR_REAL_PARAM0": first("Real"), "N_REAL_PARAMS": len(params["Real"]),
        "VR_STATUS": names["status"].vr, "VR_STEPS": names["steps"].vr, "VR_INT_PARAM0": first("Integer"),
        "N_INT_PARAMS": len(params["Integer"]), "VR_VALID": names["valid"].vr, "VR_BOOL_PARAM0": first("Boolean"),
        "N_BOOL_PARAMS": len(params["Boolean"]), "VR_STRING_PARAM0": first("String"),
        "N_STRING_PARAMS": len(params["String"]),
        "REAL_PARAMS": ",\n".join(f"    {c_number(v.start)} /* {v.name} */" for v in params["Real"]),
        "INT_PARAMS": ", ".join(str(int(v.start)) for v in params["Integer"]),
        "BOOL_PARAMS": ", ".join("fmi2True" if v.start else "fmi2False" for v in params["Boolean"]),
        "STRING_PARAMS": ",\n".join(f"    {c_string(v.start)}" for v in params["String"]),
        "Y_M_START": c_number(names["y_m"].start),
    }


def _is_ncskit_fmu(path: Path) -> bool:
    try:
        with zipfile.ZipFile(path) as z:
            return 'generationTool="ncskit' in z.read("modelDescription.xml").decode("utf-8", "replace")
    except (OSError, KeyError, zipfile.BadZipFile):
        return False


def _compile(cc: str, build: Path, identifier: str, sources) -> Path:
    objects = []
    for src in sources:
        obj = build / (Path(src).stem + ".o")
        extra = _GENERATED_CFLAGS if src == "controller.c" else ()
        cmd = [cc, *_CFLAGS, *extra, "-I", str(build), "-c", str(build / src), "-o", str(obj)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise ValueError(f"export-fmu: compiling {src} failed: {proc.stderr.strip().splitlines()[-1:]}")
        objects.append(str(obj))
    lib = build / f"{identifier}.so"
    proc = subprocess.run([cc, "-shared", "-o", str(lib), *objects, "-lm"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise ValueError(f"export-fmu: linking {lib.name} failed: {proc.stderr.strip().splitlines()[-1:]}")
    return lib


def export_fmu(design, out, *, certificate=None, compute_certificate: bool = True, force: bool = False,
               prefix: str = DEFAULT_PREFIX, cc: str | None = None) -> FmuResult:
    """Write ``design``'s controller as an FMI 2.0 co-simulation FMU (double precision) to the file ``out``.

    Parameters
    ----------
    design : Design
    out : str or Path
        The ``.fmu`` file to write (its directory is created). An existing file that is not an ncskit FMU
        is not overwritten unless ``force``.
    certificate : Certificate, str, Path or None
        See ``certificate_digest``.
    compute_certificate : bool
        Run ``ncskit.verification.certify`` when no certificate is given.
    force : bool
        Overwrite a file that ncskit did not write.
    prefix : str
        Symbol prefix of the C code; the model identifier is ``<prefix>_controller``.
    cc : str, optional
        C compiler for the Linux x86-64 binary (default: ``$CC``, else ``cc``, else ``gcc``).

    Returns
    -------
    FmuResult

    Raises
    ------
    ValueError
        For an invalid prefix, a certificate of another design, a file name without ``.fmu``, no C
        compiler, a failed build, or a build machine that is not Linux x86-64.
    FileExistsError
        When ``out`` exists, is not an ncskit FMU and ``force`` is not set.

    Examples
    --------
    >>> import tempfile, zipfile
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
    >>> res = export_fmu(d, tempfile.mkdtemp() + "/c.fmu", compute_certificate=False)
    >>> sorted(zipfile.ZipFile(res.path).namelist())[:2]
    ['binaries/linux64/ncs_controller.so', 'modelDescription.xml']
    """
    validate_prefix(prefix)
    path = Path(out)
    if path.suffix != ".fmu":
        raise ValueError(f"out = {str(path)!r}: an FMU file name ends in .fmu")
    if os.uname().sysname != "Linux" or os.uname().machine not in ("x86_64", "amd64"):
        raise ValueError(f"export-fmu: builds a linux64 binary, and this machine is {os.uname().sysname} "
                         f"{os.uname().machine}")
    if path.is_symlink():
        raise FileExistsError(f"{str(path)!r} is a symbolic link; refusing to write through it (remove it)")
    if path.exists() and (path.is_dir() or not _is_ncskit_fmu(path)) and not force:
        raise FileExistsError(f"{str(path)!r} exists and was not written by ncskit; refusing to overwrite it "
                              "(use --force)")
    path.parent.mkdir(parents=True, exist_ok=True)  # a folder that cannot be made fails before the build
    compiler = cc or os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not compiler or not shutil.which(compiler):
        raise ValueError("export-fmu: no C compiler found (set CC, or apt-get install gcc) to build the binary")
    digest = certificate_digest(design, certificate, compute=compute_certificate)
    identifier = model_identifier(prefix)
    guid = _guid(design, digest, prefix)
    variables = fmu_variables(design, digest)
    with tempfile.TemporaryDirectory(prefix="ncskit-fmu-") as tmp:
        build = Path(tmp)
        bundle = export_c(design, build / "c", certificate=digest if digest.present else None,
                          compute_certificate=False, prefix=prefix)
        sources = tuple(apply_prefix(name, prefix) for name in _SOURCES)
        headers = tuple(apply_prefix(name, prefix) for name in _HEADERS)
        for name in sources[1:] + headers[:2]:
            shutil.copy(bundle.directory / name, build / name)
        for name in FMI_HEADERS:
            (build / name).write_text(render_template(FMU_TEMPLATES[name], {}))
        (build / "fmu.c").write_text(apply_prefix(render_template("fmu.c.in", _fmu_c_values(design, variables,
                                                                                              guid)), prefix))
        lib = _compile(compiler, build, identifier, sources)
        outputs = [i + 1 for i, v in enumerate(variables) if v.causality == "output"]
        xml = render_template("modelDescription.xml.in", {
            "MODEL_NAME": escape(f"ncskit controller {design.hash[:12]}"),
            "GUID": guid,
            "DESCRIPTION": escape(_description(design, digest), {'"': "&quot;"}),
            "NCSKIT_VERSION": metadata.version("ncskit"),
            "CASADI_VERSION": ca.__version__,
            "MODEL_IDENTIFIER": identifier,
            "SOURCE_FILES": "\n".join(f'      <File name="{name}"/>' for name in sources),
            "STOP_TIME": repr(float(design.scenario.t_final)),
            "STEP_SIZE": repr(float(design.timing.h)),
            "VARIABLES": "\n".join(v.xml() for v in variables),
            "OUTPUTS": "\n".join(f'      <Unknown index="{i}" dependencies=""/>' for i in outputs),
        })
        fd, partial = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
        os.close(fd)
        partial = Path(partial)
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", xml)
            z.write(lib, f"binaries/linux64/{identifier}.so")
            for name in sources + headers:
                z.write(build / name, f"sources/{name}")
        partial.replace(path)
    return FmuResult(path, identifier, guid, digest, tuple(variables))
