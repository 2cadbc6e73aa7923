"""The prior W0 from recorded (t, y, u) data: the shipped designs' fit, and ``identify`` for a user's own data.

``record_experiment`` produces the shipped file ``data/<plant>_id.csv`` (columns t, y, u: the plant output and
the input applied at the actuator, sampled at h). It runs the true plant (RK4, zero-order hold) under a
linear stabilising tracking law driven by a multisine that sweeps Omega; it is how the data were made and is
rerun by a test (``ncskit experiment`` runs it on any design whose plant is a simulator, n = 1..4).
``identify_prior`` is the shipped designs' fit (n = 2, noise-free data): x1 = y, x2 = dy/dt and dx2/dt by
central differences, and the regression target dx2/dt - A_s[n,:] x - g_c u = W^T psi(x, u) solved by least
squares. ``identify`` is the fit for measured data of any order n = 1..4 (``ncskit identify``): it checks the
data (``check_data``), estimates the derivatives with Savitzky-Golay filters, chooses a ridge weight by
cross-validation and reports the held-out residual and the excitation (``IdentificationReport``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ncskit.design.model import rk4

__all__ = ["DATA_DIR", "IDENTIFIABLE_ORDERS", "record_experiment", "load_experiment", "identify_prior", "data_path",
           "read_data", "check_data", "identify", "IdentificationReport", "WINDOWS_S",
           "HELD_OUT_BLOCKS", "NOISE_SHARE"]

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
    """Simulate the identification experiment (plants of order n = 1..4).

    The reference r is a slow large sinusoid plus faster small ones about the centre c1 of Omega's x1, so that
    y sweeps about 90 % of Omega's half-width and x2 most of its own (the fast frequencies are lowered when a
    higher x_k would leave its bound), tracked by a linear law
    u = (r^(n) - f(x_c) - f'(x_c) (x1 - c1) + K (r - x)) / g(x_c), x_c = (c1, 0, ..., 0), with K from
    (s + 20)^n (s + 8 for n >= 3), limited to ``u_limit`` (the experiment's actuator range, independent of the controller's saturation u_max).

    Parameters
    ----------
    design : ncskit.design.Design
        A design whose plant is a simulator (its plant and sampling period h).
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
    n = design.n
    if not 1 <= n <= 4:
        raise ValueError(f"record_experiment: plant order n = {n}; implemented for n = 1..4")
    plant = design.plant
    h = design.timing.h
    x = ca.SX.sym("x", n)
    u = ca.SX.sym("u")
    step = ca.Function("step", [x, u], [rk4(lambda z: plant.dynamics(z, u, 0.0), x, h, 1)])
    # around x_c = (centre of Omega's x1, 0, ..., 0); an Omega symmetric about 0 has x_c = 0 and hw = hi
    hw = plant.omega.halfwidth
    c1 = float(plant.omega.center[0])
    x_c = np.zeros(n)
    x_c[0] = c1
    # position: 0.85 hw1 slow + 0.1 hw1 fast; velocity peaks near hw2
    # fast enough to sweep x2 (n = 2), slow enough that every x_k (k <= n) stays within about its bound
    rate = min((hw[k] / (0.1 * hw[0])) ** (1.0 / k) for k in range(1, n)) if n >= 2 else 10.0
    w = np.array([0.37, 1.0 * rate * 0.55, 1.0 * rate * 0.93])
    amp = np.array([0.85 * hw[0], 0.055 * hw[0], 0.045 * hw[0]])
    # closed-loop poles at -20 ([400, 40] for n = 2); slower for n >= 3, whose high gains saturate u_limit
    K = np.poly(np.full(n, -20.0 if n <= 2 else -8.0))[::-1][:n]
    g_nom = float(plant.g_function()(x_c))
    f_c = float(plant.f_function()(x_c))
    f_lin = float(ca.Function("fx", [x], [ca.jacobian(plant.f(x), x)])(x_c)[0])
    N = int(round(t_final / h))
    trig = (np.sin, np.cos, np.sin, np.cos)
    sign = (1.0, 1.0, -1.0, -1.0)

    def reference(t):  # r^(j) = c1 [j = 0] + sum amp w^j sin(w t + j pi / 2), j = 0..n
        r = [sign[j % 4] * np.sum(amp * w**j * trig[j % 4](w * t)) for j in range(n + 1)]
        r[0] = c1 + r[0]
        return r

    xs = np.zeros(n)
    if n != 2:  # start on the reference (r, r', ...)(0), so that no transient saturates the input
        xs = np.array(reference(0.0)[:n])
    rows = []
    for k in range(N):
        t = k * h
        r = reference(t)
        uk = r[n] - f_c - f_lin * (xs[0] - c1)
        for j in range(n):
            uk = uk + K[j] * (r[j] - xs[j])
        uk = float(np.clip(uk / g_nom, -u_limit, u_limit))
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


# ---- identification of any n = 1..4 from the user's own data ---------------------------------------------------

IDENTIFIABLE_ORDERS = (1, 2, 3, 4)
"""The plant orders ``identify`` handles."""

_DATA_COLUMNS = ("t", "y", "u")


def read_data(path) -> np.ndarray:
    """Read identification data: CSV with a header naming t, y, u (any order, more columns ignored), or npz.

    Parameters
    ----------
    path : str or Path
        ``.csv`` (comma separated, one header line) or ``.npz`` (arrays ``t``, ``y``, ``u``).

    Returns
    -------
    (N, 3) ndarray
        Rows (t, y, u), not yet checked (``check_data``).

    Examples
    --------
    >>> read_data(data_path("pendulum")).shape
    (20000, 3)
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--data {str(path)!r}: no such file")
    if path.suffix == ".npz":
        with np.load(path) as z:
            missing = [c for c in _DATA_COLUMNS if c not in z.files]
            if missing:
                raise ValueError(f"--data {path.name}: no array(s) {missing!r} (has {z.files!r}; need t, y, u)")
            cols = [np.asarray(z[c], dtype=float).ravel() for c in _DATA_COLUMNS]
        if len({c.size for c in cols}) != 1:
            raise ValueError(f"--data {path.name}: t, y, u have lengths {[c.size for c in cols]!r}")
        return np.column_stack(cols)
    with path.open() as fh:
        header = [c.strip().lower() for c in fh.readline().split(",")]
    missing = [c for c in _DATA_COLUMNS if c not in header]
    if missing:
        raise ValueError(f"--data {path.name}: header {header!r} has no column(s) {missing!r} (need t, y, u)")
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise ValueError(f"--data {path.name}: not a table of numbers ({exc})") from None
    if table.shape[1] != len(header):
        raise ValueError(f"--data {path.name}: {table.shape[1]} columns of numbers, header names {len(header)}")
    return table[:, [header.index(c) for c in _DATA_COLUMNS]]


def check_data(data: np.ndarray, design, min_samples: int = 0) -> float:
    """Reject data the fit cannot use, with one line saying why; returns the sampling period.

    Parameters
    ----------
    data : (N, 3) array
        Rows (t, y, u).
    design : ncskit.design.Design
        The design (its Omega).
    min_samples : int
        The fewest samples accepted.

    Returns
    -------
    float
        The sampling period h of the data.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> check_data(load_experiment("pendulum"), pendulum_design())
    0.001
    >>> check_data(np.array([[0.0, 0.0, 1.0], [0.0, 0.1, 1.0], [0.1, 0.2, 1.0]]), pendulum_design())
    Traceback (most recent call last):
    ...
    ValueError: data: t is not increasing (t[1] = 0 after t[0] = 0)
    """
    data = np.asarray(data, dtype=float)
    if data.ndim != 2 or data.shape[1] != 3:
        raise ValueError(f"data: shape {data.shape}, need rows (t, y, u)")
    bad = ~np.isfinite(data)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError(f"data: {_DATA_COLUMNS[j]}[{i}] = {float(data[i, j])!r} (NaN or inf; {int(bad.sum())} such values)")
    t, y, u = data.T
    N = len(t)
    if N < max(min_samples, 3):
        raise ValueError(f"data: too short ({N} samples; the fit needs at least {max(min_samples, 3)})")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        raise ValueError(f"data: t is not increasing (t[{k + 1}] = {t[k + 1]:g} after t[{k}] = {t[k]:g})")
    h = float((t[-1] - t[0]) / (N - 1))
    k = int(np.argmax(np.abs(dt - h)))
    if abs(dt[k] - h) > 1e-3 * h:
        raise ValueError(f"data: non-uniform sampling (t[{k + 1}] - t[{k}] = {dt[k]:g} s, mean step {h:g} s); "
                         f"resample to a fixed period first")
    lo, hi = design.plant.omega.lo[0], design.plant.omega.hi[0]
    out = np.flatnonzero((y < lo) | (y > hi))
    if out.size:
        k = int(out[0])
        raise ValueError(f"data: y = {y[k]:g} at t = {t[k]:g} s is outside Omega's [{lo:g}, {hi:g}] "
                         f"({out.size} samples); the prior is fitted on Omega only")
    for name, col in (("u", u), ("y", y)):
        if np.ptp(col) == 0:
            raise ValueError(f"data: no excitation ({name} is constant = {col[0]:g})")
    return round(h, 12)


@dataclass(frozen=True, eq=False)
class IdentificationReport:
    """What ``identify`` fitted and how well: the prior, the fit residuals, the excitation.

    Parameters
    ----------
    prior : ndarray
        W0 (length ``design.regressor_size``), fitted on all usable samples.
    ridge : float
        The ridge weight chosen by cross-validation (relative to the mean diagonal of R^T R).
    samples : int
        Usable samples (after the filter's edges and the samples whose state estimate leaves Omega).
    dropped : int
        Samples dropped because the estimated state left Omega.
    window : int
        Savitzky-Golay window (samples), as given or chosen.
    noise_sd : float
        The estimated standard deviation of the measurement noise on y.
    train_rms, test_rms : float
        RMS residual of the fit on 80 % of the samples, on those and on the 20 % held out
        (``HELD_OUT_BLOCKS``).
    target_rms : float
        RMS of the held-out target (the scale the residuals compare to).
    gram_condition : float
        Condition number of the Gram matrix R^T R / N.
    unexcited : tuple of int
        The regressor columns the data never excite (max |column| < 5 % of that column's peak possible).
    centers : ndarray
        The basis centers (rows), to name the unexcited ones.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> rep = identify(pendulum_design(), load_experiment("pendulum")[:8000], window=21)
    >>> rep.prior.shape, rep.window, rep.summary().splitlines()[1].startswith("ridge weight (5-fold")
    ((70,), 21, True)
    """

    prior: np.ndarray
    ridge: float
    samples: int
    dropped: int
    window: int
    noise_sd: float
    train_rms: float
    test_rms: float
    target_rms: float
    gram_condition: float
    unexcited: tuple
    centers: np.ndarray

    def summary(self) -> str:
        """The report as lines of text.

        Returns
        -------
        str
        """
        lines = [
            f"samples used: {self.samples} ({self.dropped} dropped: estimated state outside Omega); "
            f"Savitzky-Golay window {self.window} samples (noise on y: sd {self.noise_sd:.3g}, estimated)",
            f"ridge weight (5-fold cross-validation): {self.ridge:.3g}",
            f"residual RMS: fit {self.train_rms:.4g}, held-out 20 % {self.test_rms:.4g} "
            f"(held-out target RMS {self.target_rms:.4g}, ratio {self.test_rms / max(self.target_rms, 1e-300):.3f})",
            f"excitation: Gram matrix condition {self.gram_condition:.3g}; "
            f"{len(self.unexcited)} of {self.prior.size} regressor columns never excited",
        ]
        l = self.centers.shape[0]
        for j in self.unexcited[:10]:
            part = "f" if j < l else "g"
            lines.append(f"  not excited: column {j} ({part} basis function at center "
                         f"{np.round(self.centers[j % l], 4).tolist()})")
        if len(self.unexcited) > 10:
            lines.append(f"  ... and {len(self.unexcited) - 10} more")
        return "\n".join(lines)


# B-spline weights: the n-th forward difference of the n-fold integral of a zero-order-hold u, over h^n
_HOLD_WEIGHTS = {1: [1.0], 2: [0.5, 0.5], 3: [1 / 6, 4 / 6, 1 / 6], 4: [1 / 24, 11 / 24, 11 / 24, 1 / 24]}


def _held_input_filter(n, h, window):
    """The filter of u that matches the Savitzky-Golay n-th derivative of y for a zero-order-hold input.

    The derivative filter c annihilates polynomials of degree < n, so c = (forward difference)^n * e; the n-th
    difference of y = the n-fold integral of the held u is h^n times the B-spline average of u; hence
    u is filtered by h^n e * b (window - 1 weights, the first aligned with c's first).
    """
    from scipy.signal import savgol_coeffs

    c = savgol_coeffs(window, n + 2, deriv=n, delta=h, use="dot")
    quotient, _ = np.polydiv(c[::-1], np.poly(np.ones(n)))
    return h**n * np.convolve(quotient[::-1], _HOLD_WEIGHTS[n])


def _savgol_states(y, u, n, h, window):
    from scipy.signal import savgol_filter

    order = n + 2
    derivs = np.column_stack([savgol_filter(y, window, order, deriv=k, delta=h) for k in range(n + 1)])
    # u filtered so that both sides of x_n' = f + g u see the same averaging (edges are dropped by the caller)
    m = window // 2
    held = np.zeros_like(u)
    held[m: len(u) - m] = np.correlate(u, _held_input_filter(n, h, window), "valid")[: len(u) - 2 * m]
    return derivs[:, :n], derivs[:, n], held


def _ridge(G, b, lam):
    """argmin |R W - t|^2 + lam s |W|^2 from G = R^T R and b = R^T t (s = the mean diagonal of G)."""
    p = G.shape[0]
    return np.linalg.solve(G + lam * (np.trace(G) / p) * np.eye(p), b)


def _regression(design, data, h, window):
    """Rows R, target and the kept-sample bookkeeping of the regression with one Savitzky-Golay window."""
    n = design.n
    t, y, u = data.T
    X, xndot, us = _savgol_states(y, u, n, h, window)
    keep = np.zeros(len(t), bool)
    keep[window // 2: len(t) - window // 2] = True
    inside = np.all((X >= np.array(design.plant.omega.lo)) & (X <= np.array(design.plant.omega.hi)), axis=1)
    dropped = int(np.sum(keep & ~inside))
    keep &= inside
    p = design.regressor_size
    if keep.sum() < 10 * p:
        raise ValueError(f"data: too short ({int(keep.sum())} usable samples with the state inside Omega; "
                         f"the fit of {p} weights needs at least {10 * p})")
    X, xndot, us = X[keep], xndot[keep], us[keep]
    ad = design.adaptation
    target = xndot - X @ design.gains.A_s[-1, :] - ad.g_c * us
    Phi = design.basis.phi_numpy(X)
    R = Phi if ad.learn == "f_only" else np.hstack([Phi, us[:, None] * Phi])
    return R, target, Phi.shape[1], dropped


HELD_OUT_BLOCKS = (2, 7)
"""Of the samples cut into 10 equal consecutive blocks, those held out of every fit (20 %, one in each half)."""

_RIDGE_WEIGHTS = 10.0 ** np.arange(-12.0, 1.0)


def _held_out(rows: int) -> np.ndarray:
    mask = np.zeros(rows, bool)
    for k in HELD_OUT_BLOCKS:
        mask[np.array_split(np.arange(rows), 10)[k]] = True
    return mask


def _cross_validate(R, target, train, folds):
    """(relative CV error, ridge weight) of the best weight: contiguous folds of the training rows."""
    idx = np.flatnonzero(train)
    blocks = np.array_split(idx, folds)
    # the Gram matrix of each block once; a fold's training Gram is the total minus its block's
    G_b = [R[b].T @ R[b] for b in blocks]
    t_b = [R[b].T @ target[b] for b in blocks]
    G, t = sum(G_b), sum(t_b)
    cv = [sum(float(np.sum((R[b] @ _ridge(G - Gk, t - tk, lam) - target[b]) ** 2))
              for b, Gk, tk in zip(blocks, G_b, t_b)) for lam in _RIDGE_WEIGHTS]
    k = int(np.argmin(cv))
    return cv[k] / max(float(np.sum(target[idx] ** 2)), 1e-300), float(_RIDGE_WEIGHTS[k])


NOISE_SHARE = 0.05
"""The largest share of the n-th derivative estimate's RMS that measurement noise may make up (window choice)."""


def _noise_sd(y, n):
    """Measurement noise of y from its differences of order n + 2, where a smooth signal is negligible (MAD)."""
    from math import comb

    k = n + 2
    return float(np.median(np.abs(np.diff(y, k))) / 0.6745 / np.sqrt(comb(2 * k, k)))


def _noise_share(y, noise, n, h, window):
    """RMS of the noise the Savitzky-Golay n-th derivative lets through, over the RMS of that estimate."""
    from scipy.signal import savgol_coeffs, savgol_filter

    gain = np.linalg.norm(savgol_coeffs(window, n + 2, deriv=n, delta=h))
    signal = np.sqrt(np.mean(savgol_filter(y, window, n + 2, deriv=n, delta=h) ** 2))
    return noise * gain / max(signal, 1e-300)


WINDOWS_S = (0.01, 0.02, 0.05, 0.1, 0.2, 0.4, 0.8)
"""Savitzky-Golay window lengths (s) ``identify`` tries when no window is given."""


def identify(design, data: np.ndarray, window: int | None = None, folds: int = 5) -> IdentificationReport:
    """Fit W0 from recorded (t, y, u) of a plant of order n = 1..4, with a report of the fit and excitation.

    The derivatives y, y', ..., y^(n) are Savitzky-Golay estimates (polynomial order n + 2), robust to
    measurement noise; u (held constant over each sample, as applied at the actuator) is filtered by the kernel
    that matches the n-th derivative filter, so both sides of x_n' = f + g u are averaged alike.
    The regression target y^(n) - A_s[n,:] x - g_c u = W^T psi(x, u) is solved by ridge regression whose
    weight is chosen by 5-fold cross-validation over contiguous blocks of 80 % of the samples; the other 20 %
    (``HELD_OUT_BLOCKS``) are held out for the reported residual, and the prior is then refitted on all samples
    with that weight. Without ``window``, the shortest length of ``WINDOWS_S`` is taken for which the
    measurement noise (estimated from the differences of y of order n + 2) makes up at most ``NOISE_SHARE`` of
    the n-th derivative's estimate: a short window lets noise through, a long one biases the derivatives.

    Parameters
    ----------
    design : ncskit.design.Design
        The design (its basis, A_s, g_c, what is learned, Omega).
    data : (N, 3) array
        Rows (t, y, u) at a fixed sampling period (``check_data`` says why not).
    window : int, optional
        Savitzky-Golay window in samples (odd, > n + 2); default: chosen from ``WINDOWS_S`` by the noise.
    folds : int
        Cross-validation folds.

    Returns
    -------
    IdentificationReport

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> rep = identify(pendulum_design(), load_experiment("pendulum"), window=21)
    >>> rep.test_rms < 0.05 * rep.target_rms, rep.unexcited
    (True, ())
    """
    n = design.n
    if n not in IDENTIFIABLE_ORDERS:
        raise ValueError(f"identify: plant order n = {n}; implemented for n = 1..4")
    data = np.asarray(data, dtype=float)
    h = check_data(data, design)
    order = n + 2
    p = design.regressor_size
    N = len(data)
    if window is not None:
        if int(window) <= order or int(window) % 2 == 0:
            raise ValueError(f"window = {window}: the Savitzky-Golay window must be odd and exceed the polynomial "
                             f"order n + 2 = {order}")
        windows = [int(window)]
    else:
        windows = sorted({max(order + 3, int(round(w / h))) | 1 for w in WINDOWS_S})
        windows = [w for w in windows if 4 * w <= N] or windows[:1]
    check_data(data, design, min_samples=max(4 * windows[0], 10 * p))
    noise = _noise_sd(data[:, 1], n)
    window = windows[-1]
    for w in windows:  # the shortest window that keeps the noise in y^(n) under NOISE_SHARE of its signal
        if _noise_share(data[:, 1], noise, n, h, w) <= NOISE_SHARE:
            window = w
            break
    R, target, l, dropped = _regression(design, data, h, window)
    train = ~_held_out(len(R))
    _, lam = _cross_validate(R, target, train, folds)
    ad = design.adaptation
    # excitation: a column is excited when it reaches 5 % of its peak over Omega (phi <= 1, |u| <= u_max)
    peak = np.ones(l) if ad.learn == "f_only" else np.concatenate([np.ones(l), np.full(l, design.plant.u_max)])
    unexcited = tuple(int(j) for j in np.flatnonzero(np.max(np.abs(R), axis=0) < 0.05 * peak))
    gram = R.T @ R / len(R)
    if not np.any(gram):
        raise ValueError("data: no excitation (every regressor column is zero on the data)")
    cond = float(np.linalg.cond(gram))
    test = ~train
    W_train = _ridge(R[train].T @ R[train], R[train].T @ target[train], lam)
    rms = lambda r: float(np.sqrt(np.mean(r ** 2)))  # noqa: E731
    return IdentificationReport(
        prior=_ridge(R.T @ R, R.T @ target, lam), ridge=lam, samples=len(R), dropped=dropped, window=window,
        noise_sd=noise,
        train_rms=rms(R[train] @ W_train - target[train]), test_rms=rms(R[test] @ W_train - target[test]),
        target_rms=rms(target[test]), gram_condition=cond, unexcited=unexcited,
        centers=np.asarray(design.basis.centers))
