"""The ``#define`` blocks of the exported header: design settings, state layouts, step cost, certificate.

Each function returns lines of ``ncs_controller.h``; the template places them. Every index the C
wrapper and the example use comes from ``layout_defines`` over the design's layouts
(``NCS_STATE_<FIELD>_OFFSET`` / ``_LEN`` of ``controller_layout``, ``NCS_AUX_<FIELD>_OFFSET`` / ``_LEN``
of ``aux_layout``).
"""
from __future__ import annotations

import casadi as ca

from ncskit.design.closed_loop import network_bounds
from ncskit.design.predictors import rollout_blocks

from .c_syntax import c_array, c_define, c_identifier, c_number, c_string
from .digest import CertificateDigest
from .operations import operation_counts

__all__ = ["settings_defines", "layout_defines", "cost_defines", "certificate_defines"]


def layout_defines(layout, prefix: str) -> list[str]:
    """``<prefix>_SIZE`` and, per field, ``<prefix>_<FIELD>_OFFSET`` and ``<prefix>_<FIELD>_LEN``.

    Parameters
    ----------
    layout : Layout
        Named contiguous fields of a flat vector (``names``, ``sizes``).
    prefix : str
        Macro prefix, e.g. ``"NCS_STATE"``.

    Returns
    -------
    list of str
        ``#define`` lines, fields in layout order.

    Examples
    --------
    >>> from ncskit.design import Layout
    >>> [line.split()[1:] for line in layout_defines(Layout(("a", "b"), (2, 3)), "P")]
    [['P_SIZE', '5'], ['P_A_OFFSET', '0'], ['P_A_LEN', '2'], ['P_B_OFFSET', '2'], ['P_B_LEN', '3']]
    """
    lines = [c_define(f"{prefix}_SIZE", sum(layout.sizes))]
    for cname, offset, length in layout.c_offsets(prefix):
        lines.append(c_define(f"{cname}_OFFSET", offset))
        lines.append(c_define(f"{cname}_LEN", length))
    return lines


def settings_defines(design) -> list[str]:
    """The design's settings as constants: timing, predictor, gains, adaptation, reference, scenario.

    Parameters
    ----------
    design : Design

    Returns
    -------
    list of str
        ``#define`` lines (numbers bit for bit as in ``design``).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> settings_defines(pendulum_design())[2].split()[1:3]
    ['NCS_N', '2']
    """
    n, timing = design.n, design.timing
    # one-way delay m and T only when both channels share it (NCS_M_SC, NCS_M_CA are always there)
    equal = [c_define("NCS_M", timing.m_sc, "one-way delay in samples, T = m h"),
             c_define("NCS_T", c_number(timing.sensor_delay), "one-way network delay [s]")] \
        if timing.m_sc == timing.m_ca else []
    if design.observer.estimates_disturbance:
        observer_defines = [c_define("NCS_OBSERVER_L_D", c_number(design.eso.l_d),
                                     "extended-state observer: d_hat <- d_hat + h l_d y~")]
    else:
        observer_defines = [c_define("NCS_OBSERVER_B0_INIT", c_array(design.gains.b0), "vector b0 (Lemma 1)")]
    ad = design.adaptation
    ctl = design.controller
    sc = design.scenario
    ref = design.reference
    return [
        c_define("NCS_DESIGN_HASH", c_string(design.hash), "SHA-256 of the design (ncskit Design.hash)"),
        c_define("NCS_PLANT_NAME", c_string(design.plant.name if hasattr(design.plant, "name") else
                                            design.plant_settings.name)),
        c_define("NCS_N", n, "plant order"),
        *equal[:1],
        c_define("NCS_M_SC", design.timing.m_sc, "sensor-to-controller delay in samples"),
        c_define("NCS_M_CA", design.timing.m_ca, "controller-to-actuator delay in samples"),
        c_define("NCS_AGE_MIN", design.timing.m_sc, "smallest measurement age ncs_step_aged accepts [samples]"),
        c_define("NCS_AGE_MAX", network_bounds(design)[0], "largest measurement age ncs_step_aged accepts (the "
                 "bound of [network], else the nominal delay)"),
        c_define("NCS_STARTUP_HOLD", "1" if design.timing.startup == "hold" else "0",
                 "the sensor line starts empty: no measurement before step NCS_M_SC"),
        c_define("NCS_H", c_number(design.timing.h), "sampling period [s]"),
        *equal[1:],
        c_define("NCS_T_SC", c_number(timing.sensor_delay), "sensor-to-controller delay [s]"),
        c_define("NCS_T_CA", c_number(timing.actuator_delay), "controller-to-actuator delay [s]"),
        c_define("NCS_RK4_SUBSTEPS", design.timing.rk4_substeps),
        c_define("NCS_PREDICTOR", c_string(design.predictor.kind)),
        c_define("NCS_PREDICTOR_BLOCKS", rollout_blocks(design)),
        c_define("NCS_U_MAX", c_number(design.plant_settings.u_max), "actuator saturation |u| <= u_max"),
        c_define("NCS_B_D", c_number(design.plant_settings.b_d), "disturbance bound"),
        c_define("NCS_OMEGA_LO_INIT", c_array(design.plant_settings.omega_lo), "region Omega"),
        c_define("NCS_OMEGA_HI_INIT", c_array(design.plant_settings.omega_hi)),
        c_define("NCS_COMPANION_POLY_INIT", c_array(design.companion.poly), "s^n + a1 s^(n-1) + ... + an"),
        c_define("NCS_OBSERVER_L_INIT", c_array(design.output_injection), "observer gain L"),
        *observer_defines,
        c_define("NCS_CONTROLLER_LAMBDA_INIT", c_array(ctl.Lambda), "s = Lambda^T e_c"),
        c_define("NCS_CONTROLLER_K", c_number(ctl.k)),
        c_define("NCS_CONTROLLER_G_LO", c_number(ctl.g_lo), "g_hat clipped to [g_lo, g_d]"),
        c_define("NCS_ADAPT_LEARN", c_string(ad.learn)),
        c_define("NCS_ADAPT_G_C", c_number(ad.g_c)),
        c_define("NCS_ADAPT_GAMMA", c_number(ad.gamma)),
        c_define("NCS_ADAPT_SIGMA", c_number(ad.sigma)),
        c_define("NCS_ADAPT_PROJECTION", c_string(ad.projection)),
        c_define("NCS_ADAPT_RHO", c_number(ad.rho)),
        c_define("NCS_BASIS_SIZE", design.basis.size, "RBF centres l"),
        c_define("NCS_REGRESSOR_SIZE", design.regressor_size, "p"),
        c_define("NCS_REF_AMPLITUDE", c_number(ref.amplitude), "y_d = offset + A sin(omega t)"),
        c_define("NCS_REF_OMEGA", c_number(ref.omega)),
        c_define("NCS_REF_OFFSET", c_number(ref.offset)),
        c_define("NCS_SCENARIO_T_FINAL", c_number(sc.t_final)),
        c_define("NCS_SCENARIO_STEPS", f"{int(round(sc.t_final / design.timing.h))}L", "t_final / h"),
        c_define("NCS_SCENARIO_X0", c_array(design.x0), "plant initial state (example)"),
        c_define("NCS_SCENARIO_XHAT0", c_array(design.xhat0), "observer initial estimate"),
        c_define("NCS_SCENARIO_DISTURBANCE_SINE", "1" if sc.disturbance == "sine" else "0",
                 "d = d_amplitude sin(d_omega t)"),
        c_define("NCS_SCENARIO_D_AMPLITUDE", c_number(sc.d_amplitude)),
        c_define("NCS_SCENARIO_D_OMEGA", c_number(sc.d_omega)),
    ]


def cost_defines(fun: ca.Function, work_bytes: int) -> list[str]:
    """The cost of one step: flops and library calls (``operation_counts``) and the stack arrays' bytes.

    Parameters
    ----------
    fun : casadi.Function
        The generated SX controller step.
    work_bytes : int
        Bytes of the work arrays ``ncs_step_ex`` puts on the stack.

    Returns
    -------
    list of str

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x")
    >>> cost_defines(ca.Function("f", [x], [ca.exp(x) + x]), 64)[0].split()[1:3]
    ['NCS_STEP_FLOPS', '2']
    """
    ops = operation_counts(fun)
    return [c_define("NCS_STEP_FLOPS", ops["flops"], "arithmetic + compare + transcendental"),
            c_define("NCS_STEP_TRANSCENDENTAL", ops["transcendental"], "exp/sin/... calls"),
            c_define("NCS_WORK_BYTES", work_bytes, "stack arrays of one ncs_step")]


def certificate_defines(digest: CertificateDigest) -> list[str]:
    """The certificate digest as constants (``NCS_CERT_*``); radii are ``HUGE_VAL`` without a certificate.

    Parameters
    ----------
    digest : CertificateDigest

    Returns
    -------
    list of str

    Examples
    --------
    >>> certificate_defines(CertificateDigest(False))[0].split()[1:]
    ['NCS_CERT_PRESENT', '0']
    """
    lines = [
        c_define("NCS_CERT_PRESENT", "1" if digest.present else "0"),
        f"/* source: {digest.source.replace('*/', '* /')} */",
        c_define("NCS_CERT_DESIGN_HASH", c_string(digest.design_hash)),
        c_define("NCS_CERT_PASSED", "1" if (digest.present and digest.passed) else "0", "every check passed"),
    ]
    for key, value in digest.c_radii().items():
        lines.append(c_define(f"NCS_CERT_RADIUS_{c_identifier(key)}", c_number(value), f"certified radius {key!r}"))
    return lines
