"""Identification from a user's own data, n = 1..4: the fit, its report, bad data, the two commands."""
from pathlib import Path

import numpy as np
import pytest

from ncskit.design import Design, load_design
from ncskit.verification.identification import (
    check_data,
    identify,
    load_experiment,
    read_data,
    record_experiment,
)

ROOT = Path(__file__).resolve().parents[2]
DUFFING = ROOT / "examples" / "duffing.toml"

# f of a plant of each order (g = g_c = 1.1 is known, so the target is f0 alone)
F = {1: "-x1 - 0.5*x1^3", 2: "-0.2*x2 - x1 - 0.8*x1^3", 3: "-x1 - 0.5*sin(x1)*x2 - 0.3*x3",
     4: "-x1 - 2*x2 - 2*x3 - x4 + 0.3*sin(x1)"}


def design(n: int) -> Design:
    lo, hi = [-1.0] + [-2.0] * (n - 1), [1.0] + [2.0] * (n - 1)
    return Design.from_dict({
        "plant": {"name": f"order{n}", "f": F[n], "g": "1.1", "g_d": "1.5", "g0": 0.7, "u_max": 20.0, "b_d": 0.05,
                  "omega_lo": lo, "omega_hi": hi},
        "timing": {"h": 0.002, "T": 0.02},
        "companion": {"poles": [-0.1] * n},
        "basis": {"lo": lo, "hi": hi, "points": [3] * n, "widths": [0.7] + [1.4] * (n - 1)},
        "observer": {"filter_roots": [-20.0 - 5 * i for i in range(n - 1)], "alpha0": 40.0},
        "adaptation": {"learn": "f_only", "g_c": 1.1, "gamma": 1e3, "sigma": 1e-3, "projection": "box", "rho": 50.0},
        "predictor": {"kind": "rollout", "block": 4},
        "controller": {"lam": [4.0] * (n - 1), "k": 4.0, "g_lo": 0.5},
        "reference": {"amplitude": 0.3, "omega": 1.0},
    })


@pytest.fixture(scope="module")
def experiments():
    out = {}
    for n in (1, 2, 3, 4):
        d = design(n)
        out[n] = d, record_experiment(d, t_final=10.0)
    return out


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_identify_every_order_recovers_f0_on_held_out_data(experiments, n):
    d, data = experiments[n]
    assert data.shape == (5000, 3) and d.plant.omega.contains([data[:, 1].max()] + [0.0] * (n - 1))
    rep = identify(d, data)
    assert rep.prior.shape == (3 ** n,) and rep.samples > 4000 and rep.dropped == 0
    assert rep.test_rms < 0.2 * rep.target_rms, rep.summary()
    assert np.isfinite(rep.gram_condition) and rep.gram_condition >= 1
    # W0^T phi is about as close to the true f0 as the best W of this basis, on the visited states
    error, best = f0_errors(d, data, rep.prior)
    assert error < 1.5 * best + 0.03, (error, best)


def f0_errors(d, data, prior):
    """Relative RMS of W^T phi - f0 (f0 = f - A_s[n,:] x, the true f) for ``prior`` and for the best W."""
    cols = [data[:, 1]]
    for _ in range(d.n - 1):  # the clean y's derivatives
        cols.append(np.gradient(cols[-1], d.timing.h))
    x = np.column_stack(cols)[300:-300:10]
    f0 = np.array(d.plant.f_function()(x.T)).ravel() - x @ d.gains.A_s[-1, :]
    Phi = d.basis.phi_numpy(x)
    W_best = np.linalg.lstsq(Phi, f0, rcond=None)[0]
    scale = np.sqrt(np.mean(f0 ** 2))
    return (np.sqrt(np.mean((Phi @ prior - f0) ** 2)) / scale, np.sqrt(np.mean((Phi @ W_best - f0) ** 2)) / scale)


def test_noise_moves_the_window_up_and_keeps_the_fit(experiments):
    d, data = experiments[3]
    clean = identify(d, data)
    noisy = data.copy()
    noisy[:, 1] += np.random.default_rng(0).normal(0.0, 1e-4, len(data))
    rep = identify(d, noisy)
    short = identify(d, noisy, window=7)
    assert rep.noise_sd == pytest.approx(1e-4, rel=0.1) and clean.noise_sd < 1e-9
    assert rep.window > 10 * clean.window and rep.test_rms < 0.3 * rep.target_rms
    assert short.test_rms / short.target_rms > 2 * rep.test_rms / rep.target_rms   # an unsmoothed y''' is noise
    assert f0_errors(d, data, rep.prior)[0] < 1.2 * f0_errors(d, data, clean.prior)[0] + 0.02


def test_the_report_names_the_functions_the_data_never_excite(experiments):
    d, data = experiments[4]
    rep = identify(d, data)
    assert rep.unexcited, "a 10 s sweep cannot reach every corner of a 4-D box"
    text = rep.summary()
    assert f"{len(rep.unexcited)} of 81 regressor columns never excited" in text
    assert f"not excited: column {rep.unexcited[0]} (f basis function at center " in text


def test_data_files(tmp_path):
    rows = load_experiment("pendulum")[:1000]
    csv = tmp_path / "run.csv"
    # columns in another order and one more: read by the header
    np.savetxt(csv, np.column_stack([rows[:, 2], rows[:, 0], rows[:, 1], rows[:, 0] * 0]), delimiter=",",
               header="u, t, y, extra", comments="")
    assert np.array_equal(read_data(csv), rows)
    npz = tmp_path / "run.npz"
    np.savez(npz, t=rows[:, 0], y=rows[:, 1], u=rows[:, 2])
    assert np.array_equal(read_data(npz), rows)
    (tmp_path / "bad.csv").write_text("time,y,u\n0,0,0\n")
    with pytest.raises(ValueError, match=r"has no column\(s\) \['t'\]"):
        read_data(tmp_path / "bad.csv")
    np.savez(tmp_path / "bad.npz", t=rows[:, 0], y=rows[:, 1])
    with pytest.raises(ValueError, match=r"no array\(s\) \['u'\]"):
        read_data(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match="no such file"):
        read_data(tmp_path / "none.csv")


def _bad(kind):
    d = load_design(DUFFING)
    data = record_experiment(d, t_final=0.5)
    if kind == "nan":
        data[17, 1] = np.nan
    elif kind == "t":
        data[40, 0] = data[39, 0]
    elif kind == "sampling":
        data[200:, 0] += 0.0005
    elif kind == "short":
        data = data[:50]
    elif kind == "flat":
        data[:, 2] = 0.3
    elif kind == "omega":
        data[300, 1] = 1.6
    return d, data


@pytest.mark.parametrize("kind, message", [
    ("nan", "data: y[17] = nan (NaN or inf; 1 such values)"),
    ("t", "data: t is not increasing (t[40] = 0.039 after t[39] = 0.039)"),
    ("sampling", "data: non-uniform sampling (t[200] - t[199] = 0.0015 s"),
    ("short", "data: too short (50 samples; the fit needs at least 250)"),
    ("flat", "data: no excitation (u is constant = 0.3)"),
    ("omega", "data: y = 1.6 at t = 0.3 s is outside Omega's [-1.5, 1.5] (1 samples)"),
])
def test_bad_data_get_one_line(kind, message):
    d, data = _bad(kind)
    with pytest.raises(ValueError) as err:
        identify(d, data)
    assert str(err.value).startswith(message) and "\n" not in str(err.value), str(err.value)


def test_check_data_returns_the_period():
    d = load_design(DUFFING)
    assert check_data(record_experiment(d, t_final=0.1), d) == 0.001


def test_experiment_and_identify_commands(tmp_path, capsys):
    from ncskit.cli import main

    design_file = tmp_path / "duffing.toml"
    design_file.write_text(DUFFING.read_text())
    run = tmp_path / "run.csv"
    assert main(["experiment", str(design_file), "--out", str(run), "--t-final", "8", "--noise", "1e-4"]) == 0
    assert "wrote: " in capsys.readouterr().out
    assert main(["experiment", str(design_file), "--out", str(run)]) == 2          # never over a file
    assert "exists; pass --force" in capsys.readouterr().err
    before = design_file.read_text()
    assert main(["identify", str(design_file), "--data", str(run)]) == 0
    printed = capsys.readouterr().out
    assert "held-out 20 %" in printed and "Gram matrix condition" in printed
    new = tmp_path / "duffing_identified.toml"
    assert design_file.read_text() == before and new.is_file()
    fitted = load_design(new)
    assert len(fitted.adaptation.prior) == fitted.regressor_size and fitted.plant_settings.f == load_design(
        design_file).plant_settings.f
    assert main(["identify", str(design_file), "--data", str(run)]) == 2           # the output exists
    assert main(["identify", str(design_file), "--data", str(run), "--out", str(design_file), "--force"]) == 2
    assert "never overwrites it" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("t,y,u\n0,0,nan\n0.001,0,1\n0.002,0,1\n")
    assert main(["identify", str(design_file), "--data", str(bad), "--out", str(tmp_path / "x.toml")]) == 2
    assert capsys.readouterr().err.strip() == (f"ncskit identify: error: --data {bad}: u[0] = nan (NaN or inf; 1 such "
                                               f"values)")
