"""Precision of the export: what a float controller costs against the double one, measured and bounded.

``FLOAT_ACCURACY`` holds the figures measured on the pendulum benchmark (design 216c2b313586: 20 s,
rollout at m = 50, |u| up to 3.95; CasADi 3.8.2, gcc 12, x86-64; the float export calling float libm
and with the float RBF clamps; tracking figures use y_d(t - T) at the example's sample times, t >= 10 s) and the relative
bounds ``tests/export/test_export_c.py`` checks on any design. The fast observer (L of order 1e4)
amplifies the float rounding of the innovation y_m - c^T xi_hat. The double export reproduces
``loop_rollout`` to |du| <= 1e-12 (1 + |u|) at every step (bit for bit on this machine).
"""
from __future__ import annotations

__all__ = ["FLOAT_ACCURACY", "precision_text"]

FLOAT_ACCURACY = {
    "design": "pendulum_design() 216c2b313586 (rollout, m = 50, f_and_g), 20 s",
    "measured_max_abs_du": 1.55e-3,
    "measured_max_abs_u": 3.95,
    "measured_max_abs_dx1": 2.75e-5,
    "measured_max_abs_x1": 0.106,
    "measured_tracking_double": 4.006e-3,
    "measured_tracking_float": 4.019e-3,
    "bound_rel_du": 2e-3,
    "bound_rel_dx1": 1e-3,
    "bound_rel_tracking": 0.05,
}
"""Float export against the double export: figures measured on the pendulum benchmark, and the bounds the tests
check on any design: max|du| <= bound_rel_du (1 + max|u|), max|dx1| <= bound_rel_dx1 max|x1|, and the steady-state
tracking error (t >= 10 s) within bound_rel_tracking (relative) of the double export's."""


def precision_text(real: str) -> str:
    """The README's paragraph on the precision of an export.

    Parameters
    ----------
    real : {"double", "float"}
        ``casadi_real`` of the exported controller.

    Returns
    -------
    str
        Markdown: for float the measured cost against double (``FLOAT_ACCURACY``), for double the
        conditions under which the export is bit-identical with ncskit.

    Examples
    --------
    >>> precision_text("double").split(".")[0]
    'Double precision'
    """
    acc = FLOAT_ACCURACY
    if real == "float":
        return ("Single precision (`casadi_real = float`; the example's plant stays double). Measured on ncskit's "
                f"pendulum benchmark ({acc['design']}) against the double export: max |du| = "
                f"{acc['measured_max_abs_du']:g} (|u| up to {acc['measured_max_abs_u']:g}), "
                f"max |dx1| = {acc['measured_max_abs_dx1']:g} rad, steady-state tracking error "
                f"{acc['measured_tracking_float']:g} instead of {acc['measured_tracking_double']:g}. "
                "A fast observer (large L) amplifies the float rounding of the innovation. For another design, "
                "export it in double as well and compare the two `ncs_example` trajectories.")
    return ("Double precision. Without floating-point contraction (`-std=c99`, or the Makefile's "
            "`GENERATED_CFLAGS` `-ffp-contract=off`) the example reproduces ncskit's `loop_rollout` "
            "bit for bit on x86-64 (tested: |du| <= 1e-12 (1 + |u|) at every step), also with "
            "`-O3 -march=native`. With fused multiply-adds (e.g. `-O2 -march=native` in GNU mode and "
            "`GENERATED_CFLAGS=`) u moved by up to 2.3e-12 on the shipped pendulum design (2.1e-12 "
            "relative): a different rounding, no less accurate, but no longer bit-identical.")
