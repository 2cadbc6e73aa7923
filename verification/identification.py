"""The prior W0: batch least squares on recorded (y, u) data shipped with the package.

``record_experiment`` produces the shipped file ``data/<plant>_id.csv`` (columns t, y, u: the plant output and
the input applied at the actuator, sampled at h). It runs the true plant (RK4, zero-order hold) under a
linear stabilising tracking law driven by a multisine that sweeps Omega; it is how the data were made and is
rerun by a test. ``identify_prior`` only reads the data: x1 = y, x2 = dy/dt and dx2/dt by central differences,
and the regression target dx2/dt - A_s[n,:] x - g_c u = W^T psi(x, u) solved by least squares.
"""
from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np

from ncskit.design.model import rk4

__all__ = ["DATA_DIR", "record_experiment", "load_experiment", "identify_prior", "data_path"]

DATA_DIR = Path(__file__).resolve().parent / "data"


def data_path(plant_name: str) -> Path:
    """Where the shipped identification data of a plant are.

    Parameters
    ----------
    plant_name : str
        The plant's registry name, e.g. ``"pendulum"``.

    Returns
    -------
    pathlib.Path
        ``DATA_DIR / "<plant>_id.csv"`` (it may not exist).

    Examples
    --------
    >>> data_path("pendulum").name
    'pendulum_id.csv'
    """
    return DATA_DIR / f"{plant_name}_id.csv"


def record_experiment(design, t_final: float = 20.0, u_limit: float = 40.0) -> np.ndarray:
    """Simulate the identification experiment (n = 2 plants).

    The reference is a slow large sinusoid plus faster small ones, so that (x1, x2) sweeps most of Omega
    (about 90 % of each half-width), tracked by a linear law u = (r'' - f'(0) x1 + K (r - x)) / g(0) limited to
    ``u_limit`` (the experiment's actuator range, independent of the controller's saturation u_max).

    Parameters
    ----------
    design : ncskit.design.Design
        A second-order design (its plant and sampling period h).
    t_final : float
        Duration of the experiment (s).
    u_limit : float
        The experiment's input limit.

    Returns
    -------
    (N, 3) ndarray
        Rows (t, y, u) at the samples of period h.

    Examples
    --------
    >>> import numpy as np
    >>> from ncskit.design import pendulum_design
    >>> rows = record_experiment(pendulum_design(), t_final=0.5)
    >>> rows.shape, bool(np.allclose(rows, load_experiment("pendulum")[:500], atol=1e-6))  # the shipped data
    ((500, 3), True)
    """
    if design.n != 2:
        raise ValueError("record_experiment: the shipped experiment is for second-order plants")
    plant = design.plant
    h = design.timing.h
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    step = ca.Function("step", [x, u], [rk4(lambda z: plant.dynamics(z, u, 0.0), x, h, 1)])
    hi = np.array(plant.omega.hi)
    # position: 0.85 hi1 slow + 0.1 hi1 fast; velocity peaks near hi2
    w = np.array([0.37, 1.0 * hi[1] / (0.1 * hi[0]) * 0.55, 1.0 * hi[1] / (0.1 * hi[0]) * 0.93])
    amp = np.array([0.85 * hi[0], 0.055 * hi[0], 0.045 * hi[0]])
    K = np.array([400.0, 40.0])
    g_nom = float(plant.g_function()(np.zeros(2)))
    f_lin = float(ca.Function("fx", [x], [ca.jacobian(plant.f(x), x)])(np.zeros(2))[0])
    N = int(round(t_final / h))
    xs = np.zeros(2)
    rows = []
    for k in range(N):
        t = k * h
        r = np.sum(amp * np.sin(w * t))
        rd = np.sum(amp * w * np.cos(w * t))
        rdd = -np.sum(amp * w**2 * np.sin(w * t))
        uk = (rdd - f_lin * xs[0] + K[0] * (r - xs[0]) + K[1] * (rd - xs[1])) / g_nom
        uk = float(np.clip(uk, -u_limit, u_limit))
        rows.append((t, xs[0], uk))
        xs = np.array(step(xs, uk)).ravel()
    return np.array(rows)


def load_experiment(plant_name: str) -> np.ndarray:
    """The shipped identification data of a plant (ValueError, one line, when none is shipped).

    Parameters
    ----------
    plant_name : str

    Returns
    -------
    (N, 3) ndarray
        Rows (t, y, u).

    Examples
    --------
    >>> load_experiment("pendulum").shape  # 20 s at h = 1 ms
    (20000, 3)
    """
    path = data_path(plant_name)
    if not path.is_file():
        raise ValueError(f"no identification data for plant {plant_name!r} ({path.name} is not shipped)")
    return np.loadtxt(path, delimiter=",", skiprows=1)


def identify_prior(design, data: np.ndarray | None = None) -> np.ndarray:
    """W0 by batch least squares on (y, u) data (n = 2): target dx2/dt - A_s[n,:] x - g_c u on psi(x, u).

    Parameters
    ----------
    design : ncskit.design.Design
        A second-order design (its basis, A_s, g_c and what is learned).
    data : (N, 3) ndarray, optional
        Rows (t, y, u); default: the shipped data of the design's plant.

    Returns
    -------
    ndarray of length ``design.regressor_size``

    Examples
    --------
    >>> import numpy as np
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> bool(np.array_equal(identify_prior(d), d.adaptation.prior))  # the shipped design's prior is this fit
    True
    """
    if design.n != 2:
        raise ValueError("identify_prior: implemented for second-order plants")
    data = load_experiment(design.plant.name) if data is None else data
    t, y, u = data[:, 0], data[:, 1], data[:, 2]
    h = float(t[1] - t[0])
    x2 = (y[2:] - y[:-2]) / (2 * h)                 # central differences at interior samples
    x2dot = (y[2:] - 2 * y[1:-1] + y[:-2]) / h**2
    X = np.column_stack([y[1:-1], x2])
    # the input acting around sample k: the mean of the held values over [t_{k-1}, t_{k+1}]
    uk = 0.5 * (u[:-2] + u[1:-1])
    ad = design.adaptation
    target = x2dot - X @ design.gains.A_s[-1, :] - ad.g_c * uk
    Phi = design.basis.phi_numpy(X)
    R = Phi if ad.learn == "f_only" else np.hstack([Phi, uk[:, None] * Phi])
    W, *_ = np.linalg.lstsq(R, target, rcond=1e-10)
    return W
