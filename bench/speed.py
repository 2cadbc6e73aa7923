"""Speed benchmark (not a test): the same 20 s pendulum loop three ways, ratios in one run.

(a) the package: ``simulate(design, backend="compiled")``, the design's ``loop_step`` as CasADi
    generated C driven over the samples by the package's C loop (``simulation/compiled.py``; it
    computes what ``loop_step.mapaccum`` computes without mapaccum's per-level state copies),
    compiled with gcc (library cached by design hash; compile time reported separately), and the
    mapaccum on CasADi's VM (``backend="vm"``) for reference;
(b) a plain numpy loop of exactly the same discrete-time equations (design/closed_loop.py
    docstring), one Python iteration per sample, RBF evaluations vectorised over the nodes; its
    trajectory is compared with the package's to show that it is the same computation;
(c) the peer: JiTCDDE (a DDE integrator that compiles the right-hand side to C) on the
    pendulum with the transport delay as a true DDE. JiTCDDE integrates continuous-time DDEs;
    it cannot run the sampled NN observer/rollout controller, so the peer loop is the plant with
    the delayed-state feedback law u(t) = kappa(x(t - 2T), t - T), applied through the delay T
    (true f and g, no saturation), outputs every h. With the package's lambda = k = 10 this
    uncompensated loop diverges (tests/design/test_benchmark.py), so the peer uses lambda = k = 5, where it tracks within
    0.02. It is the lighter workload (no observer, no 2T rollout); see bench/RESULTS.md.

Then the batched loop's per-core throughput against the serial loop (timed alternately, every run
checked bit for bit) and a Monte Carlo of ``--mc`` runs (default 1000) of the 20 s benchmark through
the batched loop (2 forked processes by default; best of ``--mc-repeats``). Timings are the best of several runs (package 15,
spread over the numpy loop's 2; the peer's loop in the package 3; JiTCDDE once, after its
compile), so that a busy moment on the shared machine does not enter a ratio. Prints one
line per figure and ``--record`` appends the section to bench/RESULTS.md.

Usage: ``.venv/bin/python bench/speed.py [--mc 1000] [--numpy-seconds 20] [--record]``
"""
from __future__ import annotations

import argparse
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from ncskit.design import pendulum_design, rk4  # rk4: plain arithmetic, so it steps numpy arrays too
from ncskit.design.predictors import rollout_blocks
from ncskit.simulation.compiled import BATCH_LANES
from ncskit.simulation.networked import simulate


def numpy_loop(design, t_final: float):
    """The networked loop of ``design`` (rollout predictor; learn f only or f and g; box or ball) in numpy.

    Returns the plant states x_k (N, n) and the controls u_k (N,).
    """
    assert design.predictor.kind == "rollout", "the numpy loop implements the rollout predictor"
    f_and_g = design.adaptation.learn == "f_and_g"
    ball = design.adaptation.projection == "ball"
    n, h, m = design.n, design.timing.h, design.timing.m
    q = design.timing.rk4_substeps
    g = design.gains
    A_s, L = np.asarray(g.A_s, float), np.asarray(g.L, float).ravel()
    A_N, B_N, C_N = np.asarray(g.A_N, float), np.asarray(g.B_N, float), np.asarray(g.C_N, float).ravel()
    centers, widths = design.basis.centers, design.basis.widths
    inv2w2 = 0.5 / widths**2
    ad, ctl, plant = design.adaptation, design.controller, design.plant
    g_c, gamma, sigma, rad = ad.g_c, ad.gamma, ad.sigma, ad.rho
    W0 = design.prior.copy()
    lam, k_gain, g_lo, Lam = np.asarray(ctl.lam, float), ctl.k, ctl.g_lo, ctl.Lambda
    u_max = plant.u_max
    g_d = float(plant.g_d_function()(np.zeros(n)))  # constant for the pendulum
    pr = plant.params
    ga, mc, mp, l = pr["g_a"], pr["m_c"], pr["m"], pr["l"]
    r = design.predictor.block
    steps = 2 * m // r

    def phi(x):
        z = x - centers
        return np.exp(-(z * z) @ inv2w2)

    nl = centers.shape[0]
    sgn = plant.g_sign

    def nn_rhs(x, v, W):
        out = A_s @ x
        p_ = phi(x)
        hx = g_c * v + W[:nl] @ p_
        if f_and_g:
            hx += v * (W[nl:] @ p_)
        out[-1] += hx
        return out

    def plant_rhs(x, u, d):
        c, s = np.cos(x[0]), np.sin(x[0])
        S = l * (4.0 / 3.0 - mp * c * c / (mc + mp))
        f = (ga * s - mp * l * x[1] ** 2 * c * s / (mc + mp)) / S
        gg = (c / (mc + mp)) / S
        return np.array([x[1], f + gg * u + d])

    t = design.timing.sample_times(t_final)
    N = t.size
    R = design.reference.vector(t, n)
    D = design.scenario.disturbance_profile().samples(t)
    x = design.x0.copy()
    xi = design.xhat0.copy()
    zeta = np.zeros((n - 1, W0.size))
    W = W0.copy()
    ubuf = np.zeros(2 * m)
    yline = np.full(m, x[0])
    uline = np.zeros(m)
    X = np.empty((N, n))
    U = np.empty(N)
    for k in range(N):
        X[k] = x
        y_m = yline[m - 1]
        y_t = y_m - xi[0]
        # predictor: rollout over the 2m stored inputs, oldest first
        u_chrono = ubuf[::-1]
        z = xi
        for j in range(steps):
            u_bar = u_chrono[j * r:(j + 1) * r].sum() / r
            z = rk4(lambda s, u_bar=u_bar: nn_rhs(s, u_bar, W), z, r * h, q)
        x_p = z
        # control law
        e_c = x_p - R[:n, k]
        s = Lam @ e_c
        p_p = phi(x_p)
        g_raw = g_c + (W[nl:] @ p_p if f_and_g else 0.0)
        g_clip = sgn * min(max(sgn * g_raw, g_lo), g_d)
        f_hat = W[:nl] @ p_p + A_s[-1] @ x_p
        shaping = lam @ e_c[1:]
        u = min(max((-f_hat + R[n, k] - shaping - k_gain * s) / g_clip, -u_max), u_max)
        v = ubuf[2 * m - 1]
        # observer, filter, adaptation
        xi_next = rk4(lambda s_: nn_rhs(s_, v, W), xi, h, q) + h * L * y_t
        p_xi = phi(xi)
        psi = np.concatenate([p_xi, v * p_xi]) if f_and_g else p_xi
        psi_f = C_N @ zeta
        zeta = zeta + h * (A_N @ zeta + np.outer(B_N, psi))
        W_step = W + h * gamma * (psi_f * y_t - sigma * (W - W0))
        if ball:
            W = W0 + (W_step - W0) * (rad / max(np.linalg.norm(W_step - W0), rad))
        else:
            W = np.clip(W_step, W0 - rad, W0 + rad)
        xi = xi_next
        ubuf = np.concatenate([[u], ubuf[:-1]])
        # network and plant
        u_app = uline[m - 1]
        U[k] = u
        x = rk4(lambda s_: plant_rhs(s_, u_app, D[k]), x, h, q)
        yline = np.concatenate([[X[k, 0]], yline[:-1]])
        uline = np.concatenate([[u], uline[:-1]])
    return X, U


def jitcdde_peer(design, t_final: float, dt_out: float):
    """The pendulum with delayed-state feedback as a DDE in JiTCDDE; returns (compile s, run s, x)."""
    import symengine as se
    from jitcdde import jitcdde, t as jt, y as jy

    T = design.timing.T
    pr = design.plant.params
    ga, mc, mp, l = pr["g_a"], pr["m_c"], pr["m"], pr["l"]
    lam, k_gain = 5.0, 5.0  # lambda = k = 10 diverges without delay compensation
    A, w = design.reference.amplitude, design.reference.omega
    da, dw = design.scenario.d_amplitude, design.scenario.d_omega

    def f_g(x1, x2):
        S = l * (se.Rational(4, 3) - mp * se.cos(x1) ** 2 / (mc + mp))
        f = (ga * se.sin(x1) - mp * l * x2**2 * se.cos(x1) * se.sin(x1) / (mc + mp)) / S
        return f, (se.cos(x1) / (mc + mp)) / S

    tau = jt - T  # the controller's time for the input applied at t
    xi1, xi2 = jy(0, jt - 2 * T), jy(1, jt - 2 * T)  # the measurement that controller used
    yd, yd1, yd2 = A * se.sin(w * tau), A * w * se.cos(w * tau), -A * w**2 * se.sin(w * tau)
    fx, gx = f_g(xi1, xi2)
    e1, e2 = xi1 - yd, xi2 - yd1
    s = lam * e1 + e2
    u_delayed = (-fx + yd2 - lam * e2 - k_gain * s) / gx
    f_now, g_now = f_g(jy(0), jy(1))
    rhs = [jy(1), f_now + g_now * u_delayed + da * se.sin(dw * jt)]
    dde = jitcdde(rhs, verbose=False)
    x0 = design.x0
    dde.constant_past(list(x0), time=0.0)
    dde.set_integration_parameters(atol=1e-8, rtol=1e-8)
    start = time.perf_counter()
    dde.compile_C(simplify=False, do_cse=False, verbose=False)
    comp = time.perf_counter() - start
    start = time.perf_counter()
    dde.step_on_discontinuities()  # constant past: kinks at t = 0, 2T, 4T, ...
    times = np.arange(dt_out, t_final + 1e-12, dt_out)
    import warnings

    with warnings.catch_warnings():  # samples inside the first (discontinuity) step are interpolated
        warnings.simplefilter("ignore", UserWarning)
        X = np.array([dde.integrate(tt) for tt in times])
    run = time.perf_counter() - start
    return comp, run, X


def package_peer_loop(design, t_final: float):
    """JiTCDDE's peer loop in the package's machinery: shift registers, ZOH, RK4 over h, compiled mapaccum.

    Same plant (``design.plant_step``), same delayed-state law kappa(x(t - 2T), t - T) with
    lambda = k = 5, sampled at h: the controller at t_k sees x_{k-m}, its input reaches the
    plant m samples later; run by the package's compiled loop driver. Returns (compile-or-load s,
    run s, x (N, n)).
    """
    import casadi as ca

    from ncskit.design.closed_loop import plant_step
    from ncskit.simulation.compiled import CompiledLoop

    n, m = design.n, design.timing.m
    plant = design.plant
    lam, k_gain = 5.0, 5.0
    st = ca.SX.sym("st", n + n * m + m)  # x, sensor line of states [x_{k-1}..x_{k-m}], actuator line
    x = st[:n]
    xline = ca.reshape(st[n:n + n * m], n, m)
    uline = st[n + n * m:]
    r = ca.SX.sym("r", n + 1)
    d = ca.SX.sym("d")
    xi = xline[:, m - 1]
    e = xi - r[:n]
    s = lam * e[0] + e[1]
    u = (-plant.f(xi) + r[n] - lam * e[1] - k_gain * s) / plant.g(xi)
    x_next = plant_step(design)(x, uline[m - 1], d)
    nxt = ca.vertcat(x_next, x, ca.reshape(xline[:, : m - 1], n * (m - 1), 1), u, uline[: m - 1])
    step = ca.Function("peer_step", [st, r, d], [nxt, x])
    start = time.perf_counter()
    loop = CompiledLoop(design, step=step, key="jitcdde-peer")
    t_comp = time.perf_counter() - start
    t = design.timing.sample_times(t_final)
    # the controller at t_k uses the reference at its own time t_k (as the DDE's kappa(., t - T) does
    # for the input that lands at t)
    Rall = design.reference.vector(t, n)
    Dall = design.scenario.disturbance_profile().samples(t)
    state = np.concatenate([design.x0, np.tile(design.x0, m), np.zeros(m)])
    start = time.perf_counter()
    _, X = loop.run(state, Rall, Dall)
    run = time.perf_counter() - start
    return t_comp, run, X.T


def compiled_mapaccum(design, t_final: float):
    """``loop_step.mapaccum(2000)`` generated as C and compiled (the compiled backend of the first
    session): (compile-or-load s, best run s) over ``t_final``."""
    import casadi as ca

    from ncskit.design.closed_loop import initial_loop_state
    from ncskit.simulation.compiled import compile_function, rollout_function

    n = design.n
    t = design.timing.sample_times(t_final)
    N = t.size
    per_call = 2000 if N % 2000 == 0 else N
    start = time.perf_counter()
    fun = compile_function(rollout_function(design, per_call, with_states=False), design.hash)
    comp = time.perf_counter() - start
    R = design.reference.vector(t, n)
    D = design.scenario.disturbance_profile().samples(t)[None, :]
    best = np.inf
    for _ in range(3):
        s = ca.DM(initial_loop_state(design))
        start = time.perf_counter()
        for k in range(0, N, per_call):
            s, G = fun(s, R[:, k:k + per_call], D[:, k:k + per_call])
            G.full()
        best = min(best, time.perf_counter() - start)
    return comp, best


def batched_throughput(design, t_final: float, runs: int = 16, repeats: int = 5) -> str:
    """Per-core throughput of the batched loop against the serial one, timed alternately in this run.

    The same ``runs`` runs (own initial states and disturbances, shared reference) over ``t_final``:
    serially through ``CompiledLoop.run`` (the unbatched loop), then through ``BatchedLoop.run``
    (``BATCH_LANES`` runs in lockstep), one thread each, ``repeats`` times alternately; best of each.
    Checks that every run is the same bit for bit.
    """
    from ncskit.design.closed_loop import initial_loop_state
    from ncskit.simulation.compiled import BatchedLoop, compiled_loop

    t = design.timing.sample_times(t_final)
    R = design.reference.vector(t, design.n)
    rng = np.random.default_rng(0)
    S0 = np.stack([initial_loop_state(design, design.x0 + 0.01 * rng.standard_normal(design.n))
                   for _ in range(runs)])
    D = design.plant.b_d * (2 * rng.random((runs, t.size)) - 1)
    serial, batched = compiled_loop(design), BatchedLoop(design)
    # wall time and this process's CPU time: on a shared machine the CPU time leaves out the time slices
    # other jobs took, so its ratio is the per-core figure
    clocks = (time.perf_counter, time.process_time)
    t_serial, t_batched = [[], []], [[], []]
    for _ in range(repeats):
        start = [c() for c in clocks]
        ref = [serial.run(S0[j], R, D[j]) for j in range(runs)]
        for i, c in enumerate(clocks):
            t_serial[i].append(c() - start[i])
        start = [c() for c in clocks]
        final, diags = batched.run(S0, R, D)
        for i, c in enumerate(clocks):
            t_batched[i].append(c() - start[i])
    same = all(np.array_equal(final[j], ref[j][0][:, 0]) and np.array_equal(diags[j], ref[j][1].T)
               for j in range(runs))
    samples = runs * t.size
    us = [(min(s) / samples * 1e6, min(b) / samples * 1e6) for s, b in zip(t_serial, t_batched)]
    ratio = us[1][0] / us[1][1]
    return (f"batched loop ({batched.lanes} lanes, {runs} runs x {t_final:g} s, one thread, best of {repeats} "
            f"alternated): CPU time {us[1][1]:.3f} us per sample against {us[1][0]:.3f} us serial: {ratio:.2f}x per "
            f"core (target >= 2.5x: {'met' if ratio >= 2.5 else 'MISSED'}); wall {us[0][1]:.3f} against "
            f"{us[0][0]:.3f} us ({us[0][0] / us[0][1]:.2f}x); every run bit-identical: {same}")


def _machine() -> str:
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        keep = [ln for ln in lscpu.splitlines() if ln.split(":")[0].strip() in
                ("Architecture", "CPU(s)", "Model name", "Thread(s) per core", "CPU MHz", "L2 cache", "L3 cache")]
    except OSError:
        keep = ["lscpu unavailable"]
    import casadi

    load = Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else ["?"]
    return "\n".join(["    " + " ".join(k.split()) for k in keep] +
                     [f"    python {platform.python_version()}, casadi {casadi.__version__}, numpy {np.__version__}",
                      f"    load average at start (1/5/15 min, CPU shared with other agents): {' '.join(load)}"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=20.0)
    ap.add_argument("--numpy-seconds", type=float, default=20.0, help="horizon of the numpy loop (scaled to t-final)")
    ap.add_argument("--mc", type=int, default=1000, help="Monte Carlo runs (0 skips)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--processes", type=int, default=2, help="Monte Carlo worker processes (forked)")
    ap.add_argument("--mc-repeats", type=int, default=2, help="Monte Carlo timings (the best is reported)")
    ap.add_argument("--mc-only", action="store_true", help="only the batched loop and the Monte Carlo lines")
    ap.add_argument("--record", action="store_true", help="append the figures to bench/RESULTS.md")
    args = ap.parse_args(argv)
    design = pendulum_design()
    tf = args.t_final
    lines = [f"Machine:\n{_machine()}", f"Loop: pendulum benchmark, {tf:g} s, h = 1 ms ({int(tf / 1e-3)} samples), "
             f"T = 50 ms, predictor {design.predictor.kind} ({rollout_blocks(design)} rollout blocks)"]

    def say(msg):
        print(msg, flush=True)
        lines.append(msg)

    print(lines[0], flush=True)
    if not args.mc_only:
        t0 = time.perf_counter()
        simulate(design, 0.1, backend="compiled")  # compiles (or loads) the library for this design
        say(f"compiled backend: compile-or-load {time.perf_counter() - t0:.2f} s (gcc, cached by design hash)")
        # the package is timed 5 times before, between and after the two numpy runs, so that its best
        # time and the numpy loop's come from the same stretch of the (shared) machine's time
        pkg_runs = []

        def time_package():
            pkg_runs.extend(simulate(design, tf, backend="compiled").wall_time for _ in range(5))

        time_package()
        vm = simulate(design, tf).wall_time
        ref = simulate(design, min(args.numpy_seconds, tf))
        np_runs = []
        for _ in range(2):
            t0 = time.perf_counter()
            X, U = numpy_loop(design, min(args.numpy_seconds, tf))
            np_runs.append((time.perf_counter() - t0) * tf / min(args.numpy_seconds, tf))
            time_package()
        pkg = min(pkg_runs)
        np_time = min(np_runs)
        say(f"(a) package, compiled loop (CasADi-generated step, C driver): {pkg:.4f} s (best of {len(pkg_runs)} "
            f"taken before, between and after the numpy runs; worst {max(pkg_runs):.4f} s), "
            f"{pkg / (tf / design.timing.h) * 1e6:.2f} us per sample")
        say(f"    package, mapaccum on CasADi's VM: {vm:.3f} s")
        acc_comp, acc_run = compiled_mapaccum(design, tf)
        say(f"(a') the same loop_step as a compiled CasADi mapaccum (2000-sample chunks, the backend before the C "
            f"driver): {acc_run:.4f} s (best of 3; compile-or-load {acc_comp:.1f} s)")
        diff = float(np.max(np.abs(X - ref.x)))
        scaled = "" if args.numpy_seconds >= tf else f" (measured over {args.numpy_seconds:g} s, scaled)"
        say(f"(b) numpy loop: {np_time:.2f} s (best of 2: {', '.join(f'{v:.2f}' for v in np_runs)}){scaled}; "
            f"max |x_numpy - x_package| = {diff:.2e} (same equations)")
        try:
            comp, run, Xj = jitcdde_peer(design, tf, design.timing.h)
            say(f"(c) JiTCDDE peer (delayed-state feedback DDE, atol=rtol=1e-8, output every 1 ms): {run:.3f} s "
                f"(+ {comp:.1f} s C compile); final |x1| = {abs(Xj[-1, 0]):.3g}")
        except ImportError as exc:
            run = float("nan")
            say(f"(c) JiTCDDE not installed ({exc}); pip install 'ncskit[bench]'")
        pcomp, prun, Xp = package_peer_loop(design, tf)
        prun = min([prun] + [package_peer_loop(design, tf)[1] for _ in range(2)])
        say(f"(c') the peer's loop in the package machinery (shift registers, ZOH, RK4 h, compiled loop): "
            f"{prun:.4f} s (best of 3; compile-or-load {pcomp:.1f} s); final |x1| = {abs(Xp[-1, 0]):.3g}")
        say(f"ratios: numpy / package = {np_time / pkg:.1f}x (target >= 200x: {'met' if np_time / pkg >= 200 else 'MISSED'}); "
            f"JiTCDDE / package = {run / pkg:.2f}x (target > 1: {'met' if run / pkg > 1 else 'MISSED'}); "
            f"VM / compiled = {vm / pkg:.1f}x; same loop: JiTCDDE / package = {run / prun:.1f}x; "
            f"numpy / compiled mapaccum = {np_time / acc_run:.1f}x")
    if args.mc:
        say(batched_throughput(design, tf))
        from ncskit.simulation.monte_carlo import monte_carlo

        monte_carlo(design, 2, t_final=tf, threads=args.threads, progress=False)  # compile/load outside the timing
        walls = []
        for _ in range(args.mc_repeats):
            mc = monte_carlo(design, args.mc, t_final=tf, threads=args.threads, processes=args.processes)
            walls.append(mc.wall_time)
        wall = min(walls)
        per_1000 = wall / mc.runs * 1000
        proj = "" if mc.runs == 1000 else f", i.e. {per_1000:.1f} s projected for 1000 runs"
        say(f"Monte Carlo (batched loop, {BATCH_LANES} lanes): {mc.runs} runs x {tf:g} s in {wall:.1f} s on "
            f"{args.threads} threads x {args.processes} processes (best of {len(walls)}: "
            f"{', '.join(f'{w:.1f}' for w in walls)} s; {wall / mc.runs * 1e3:.1f} ms per run{proj}, "
            f"{int(mc.diverged.sum())} diverged; target 1000 runs <= 6 s: {'met' if per_1000 <= 6 else 'MISSED'})")
    if args.record:
        record_results("bench/speed.py", lines)
    return 0


def record_results(script: str, lines: list) -> None:
    """Append ``lines`` to bench/RESULTS.md as a section headed by ``script`` and the time."""
    path = Path(__file__).with_name("RESULTS.md")
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    block = "\n".join(["", f"### {script} run, {stamp}", "", "```", *lines, "```", ""])
    with path.open("a") as fh:
        fh.write(block)
    print(f"appended to {path}")


if __name__ == "__main__":
    sys.exit(main())
