"""The FMI 2.0 co-simulation FMU: fmpy validates it, and co-simulated with fmpy against the plant it reproduces
ncskit's loop (20 s of the pendulum benchmark, |du| <= 1e-12 (1 + |u|) at every step)."""
from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from ncskit.design import diag_layout, plant_step

fmpy = pytest.importorskip("fmpy", reason="fmpy not installed (pip install fmpy: a test dependency)")
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from ncskit.export.digest import CertificateDigest  # noqa: E402
from ncskit.export.fmu import _is_ncskit_fmu, export_fmu  # noqa: E402

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                                reason="no C compiler: the FMU's binary cannot be built")

DIGEST = CertificateDigest(True, "", True, {"observer": 0.0125, "prediction": 0.03, "tracking": float("inf")},
                           "made up for the FMU tests")


@pytest.fixture(scope="module")
def fmu(tmp_path_factory, pendulum):
    digest = CertificateDigest(True, pendulum.hash, True, DIGEST.radii, DIGEST.source)
    return export_fmu(pendulum, tmp_path_factory.mktemp("fmu") / "ctrl.fmu", certificate=digest)


@pytest.fixture(scope="module")
def slave(fmu, tmp_path_factory):
    md = fmpy.read_model_description(str(fmu.path))
    unzipped = fmpy.extract(str(fmu.path), str(tmp_path_factory.mktemp("fmu_unzipped")))
    vr = {v.name: v.valueReference for v in md.modelVariables}

    def make():
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="controller")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        return s

    return {"make": make, "vr": vr, "md": md}


def test_fmpy_validates_the_fmu(fmu, pendulum):
    assert validate_fmu(str(fmu.path)) == []
    with zipfile.ZipFile(fmu.path) as z:
        names = set(z.namelist())
        root = ET.fromstring(z.read("modelDescription.xml"))
    assert {"binaries/linux64/ncs_controller.so", "sources/fmu.c", "sources/controller.c",
            "sources/ncs_controller.c", "sources/fmi2Functions.h"} <= names
    assert root.get("fmiVersion") == "2.0" and root.find("CoSimulation").get("modelIdentifier") == "ncs_controller"
    description = root.get("description")
    assert pendulum.hash in description and "all checks passed: yes" in description and "observer = 0.0125" in description
    variables = {v.get("name"): v for v in root.iter("ScalarVariable")}
    causality = {name: v.get("causality") for name, v in variables.items()}
    assert [n for n, c in causality.items() if c == "input"] == ["y_m", "ref0", "ref1", "ref2", "valid"]
    assert causality["u"] == "output" and causality["status"] == "output"
    params = {n: v[0].get("start") for n, v in variables.items() if causality[n] == "parameter"}
    assert float(params["h"]) == pendulum.timing.h and float(params["L2"]) == pendulum.gains.L[1]
    assert float(params["y_max"]) == pendulum.plant_settings.omega_hi[0] and params["cert_radius_tracking"] == "INF"
    assert params["design_hash"] == pendulum.hash
    step = float(root.find("DefaultExperiment").get("stepSize"))
    assert step == pendulum.timing.h


def test_cosimulation_with_fmpy_reproduces_the_python_loop(slave, pendulum, pendulum_python_loop):
    """fmpy steps the FMU; the plant (ncskit's plant_step) and the two delay lines close the loop, for 20 s."""
    run = pendulum_python_loop
    R, D, N = run["R"], run["D"][0], run["N"]
    u_py = diag_layout(pendulum.n).get(run["G"], "u")[:, 0]
    vr, fmu = slave["vr"], slave["make"]()
    h, m = pendulum.timing.h, pendulum.timing.m
    ins = [vr["y_m"]] + [vr[f"ref{i}"] for i in range(pendulum.n + 1)]
    plant = plant_step(pendulum)
    x = np.array(pendulum.x0, dtype=float)
    yline, uline = [x[0]] * m, [0.0] * m
    u_fmu = np.empty(N)
    for k in range(N):
        fmu.setReal(ins, [yline[-1], *R[:, k]])
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        u_fmu[k] = fmu.getReal([vr["u"]])[0]
        y_now = x[0]
        x = np.asarray(plant(x, uline[-1], D[k])).ravel()
        yline, uline = [y_now] + yline[:-1], [u_fmu[k]] + uline[:-1]
    status = fmu.getInteger([vr["status"], vr["steps"]])
    fmu.terminate()
    fmu.freeInstance()
    du = np.abs(u_fmu - u_py)
    assert np.all(du <= 1e-12 * (1 + np.abs(u_py))), f"max |du| = {du.max():.3g} at step {int(du.argmax())}"
    assert status == [0, N] and np.max(np.abs(u_py)) > 1.0 and N * h == pendulum.scenario.t_final


def test_fmpy_simulate_with_input_signals(fmu, pendulum, pendulum_python_loop):
    """fmpy.simulate_fmu replays the loop's inputs (y_m, reference, valid) for 2 s: the recorded u is the loop's."""
    run = pendulum_python_loop
    lay = diag_layout(pendulum.n)
    N, h = 2000, pendulum.timing.h
    names = ["time", "y_m"] + [f"ref{i}" for i in range(pendulum.n + 1)] + ["valid"]
    signals = np.zeros(N, dtype=[(n, np.float64) for n in names[:-1]] + [("valid", np.bool_)])
    signals["time"] = np.arange(N) * h
    signals["y_m"] = lay.get(run["G"], "y_m")[:N, 0]
    for i in range(pendulum.n + 1):
        signals[f"ref{i}"] = run["R"][i, :N]
    signals["valid"] = True
    out = fmpy.simulate_fmu(str(fmu.path), start_time=0.0, stop_time=(N - 1) * h, step_size=h, input=signals,
                            output=["u", "status"], output_interval=h)
    u_py = lay.get(run["G"], "u")[:N, 0]
    # fmpy records the outputs after each doStep at the next communication point: u(t_k) appears at t_{k+1}
    assert np.allclose(out["time"][1:], signals["time"][1:], rtol=0, atol=1e-12)
    du = np.abs(out["u"][1:] - u_py[:N - 1])
    assert np.all(du <= 1e-12 * (1 + np.abs(u_py[:N - 1]))), du.max()
    assert np.all(out["status"][1:] == 0)


def test_fmu_keeps_its_constants_and_rejects_what_the_c_rejects(slave, pendulum):
    vr, fmu = slave["vr"], slave["make"]()
    h = pendulum.timing.h
    fmu.setReal([vr["h"]], [h])  # the exported value is accepted
    with pytest.raises(Exception):
        fmu.setReal([vr["h"]], [2 * h])
    with pytest.raises(Exception):
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=2 * h)
    fmu.setReal([vr["y_m"], vr["ref0"], vr["ref1"], vr["ref2"]], [5.0, 0.0, 0.0, 0.0])  # outside Omega's x1 range
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
    assert fmu.getInteger([vr["status"], vr["steps"]]) == [-6, 0] and fmu.getReal([vr["u"]]) == [0.0]
    fmu.setBoolean([vr["valid"]], [False])
    fmu.doStep(currentCommunicationPoint=h, communicationStepSize=h)
    assert fmu.getInteger([vr["status"], vr["steps"]]) == [1, 1]
    saved = fmu.getFMUState()
    u1 = fmu.getReal([vr["u"]])
    fmu.doStep(currentCommunicationPoint=2 * h, communicationStepSize=h)
    fmu.setFMUState(saved)
    assert fmu.getInteger([vr["steps"]]) == [1] and fmu.getReal([vr["u"]]) == u1
    fmu.freeFMUState(saved)
    fmu.terminate()
    fmu.freeInstance()


def test_export_fmu_refuses_other_files_and_bad_arguments(tmp_path, pendulum):
    small = pendulum.with_(timing={"T": 0.002}, predictor={"block": 1})
    mine = tmp_path / "mine.fmu"
    mine.write_text("not an FMU")
    with pytest.raises(FileExistsError, match="--force"):
        export_fmu(small, mine, compute_certificate=False)
    assert mine.read_text() == "not an FMU"
    with pytest.raises(ValueError, match="ends in .fmu"):
        export_fmu(small, tmp_path / "c.zip", compute_certificate=False)
    with pytest.raises(ValueError, match="prefix"):
        export_fmu(small, tmp_path / "c.fmu", compute_certificate=False, prefix="Bad")
    assert not (tmp_path / "c.fmu").exists()


def test_cli_export_fmu(tmp_path, pendulum):
    from ncskit.cli import main

    toml = tmp_path / "d.toml"
    toml.write_text(pendulum.with_(timing={"T": 0.002}, predictor={"block": 1}).to_toml())
    out = tmp_path / "c.fmu"
    assert main(["export-fmu", str(toml), "--out", str(out), "--no-certify", "--prefix", "pend"]) == 0
    assert validate_fmu(str(out)) == [] and "binaries/linux64/pend_controller.so" in zipfile.ZipFile(out).namelist()
    assert _is_ncskit_fmu(out)  # so a second export overwrites it without --force
    assert main(["export-fmu", str(toml), "--out", str(tmp_path / "c.txt"), "--no-certify"]) == 2


def test_unequal_delays_export_a_valid_fmu(tmp_path, pendulum):
    """T_sc != T_ca: the FMU states both delays (and no single one-way T or m), and fmpy validates it."""
    d = pendulum.with_(timing={"T_sc": 0.02, "T_ca": 0.06})
    result = export_fmu(d, tmp_path / "uneq.fmu", certificate=CertificateDigest(True, d.hash, True, DIGEST.radii,
                                                                                  DIGEST.source))
    assert validate_fmu(str(result.path)) == []
    md = fmpy.read_model_description(str(result.path))
    start = {v.name: v.start for v in md.modelVariables}
    assert (start["m_sc"], start["m_ca"], float(start["T_sc"]), float(start["T_ca"])) == ("20", "60", 0.02, 0.06)
    assert "m" not in start and "T" not in start and "T_sc = 20 ms, T_ca = 60 ms" in md.description
