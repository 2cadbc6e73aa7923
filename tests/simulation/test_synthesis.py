"""``synthesize``: the [synthesize] table's validation, the search on a small plant of its own (a first-order tank),
its front and chosen design re-certified, the same front on a real Dask LocalCluster, and the command line."""
from __future__ import annotations

import math

import pytest

from ncskit.cli import main
from ncskit.design import Design
from ncskit.simulation import Engine
from ncskit.simulation.synthesis import (
    Candidate,
    SearchSpace,
    front_table,
    pareto_front,
    search_table,
    synthesize,
)
from ncskit.verification import certify

TANK = """
format = "ncskit-design/2"

[plant]
name = "tank"
f = "-c*sqrt(x1)/A"
g = "k/A"
g_d = "1.2*k/A"
g0 = 0.7
u_max = 12.0
b_d = 0.02
omega_lo = [0.2]
omega_hi = [1.8]

[plant.params]
A = 1.0
c = 0.5
k = 0.8

[timing]
h = 0.001
T = 0.02
startup = "fill"

[companion]
poles = [-0.1]

[basis]
lo = [0.2]
hi = [1.8]
points = [5]
widths = [0.4]

[observer]
filter_roots = []
alpha0 = 20.0

[adaptation]
learn = "f_only"
g_c = 0.8
gamma = 100.0
sigma = 0.001
projection = "box"
rho = 0.2

[predictor]
kind = "rollout"
block = 8

[controller]
lam = []
k = 10.0
g_lo = 0.5

[reference]
amplitude = 0.2
omega = 0.5
offset = 1.0

[scenario]
t_final = 3.0
x0 = [1.0]
xhat0 = [1.0]
disturbance = "sine"
d_amplitude = 0.02
d_omega = 2.0
initial_radius = 0.05
"""
BUDGET, SEED = 10, 3  # two generations of 5: the initial population and one of differential evolution


@pytest.fixture(scope="module")
def tank_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("tank") / "tank.toml"
    path.write_text(TANK)
    return path


@pytest.fixture(scope="module")
def tank(tank_file):
    return Design.from_toml(TANK)


@pytest.fixture(scope="module")
def space(tank):
    # u_max fixed: each Dask worker then computes the plant's interval bounds for one level only
    return SearchSpace.default(tank).narrowed({"plant": {"u_max": [12.0, 12.0]}})


@pytest.fixture(scope="module")
def local(tank, space):
    return synthesize(tank, budget=BUDGET, seed=SEED, space=space, engine=Engine(workers=2), progress=False,
                      delay_margins=False)


@pytest.mark.parametrize("table, message", [
    ({"controller": {"kk": [1.0, 2.0]}}, "synthesize.controller.kk: unknown name"),
    ({"controller": {"k": [5.0, 2.0]}}, r"synthesize.controller.k = \[5.0, 2.0\]: lo > hi"),
    ({"controller": {"k": [float("nan"), 2.0]}}, "synthesize.controller.k = .*must be finite"),
    ({"controller": {"k": [1.0]}}, r"synthesize.controller.k = \[1.0\]: need the pair \[lo, hi\]"),
    ({"adaptation.rho": [0.0, 1.0]}, "synthesize.adaptation.rho = .*must be > 0"),
    ({"basis": {"points": [2.5, 4]}}, "synthesize.basis.points = .*integers >= 1"),
    ({"observer": {"filter_roots": [-5.0, 1.0]}}, "synthesize.observer.filter_roots = .*must be < 0"),
])
def test_the_synthesize_table_is_validated_with_one_line_naming_the_key(tank, table, message):
    with pytest.raises(ValueError, match=message) as info:
        SearchSpace.default(tank).narrowed(table)
    assert "\n" not in str(info.value)


def test_the_table_narrows_the_default_bounds_and_the_design_skips_it(tank, tank_file, tmp_path):
    space = SearchSpace.default(tank)
    assert space.bound("controller.k").lo == (2.5,) and space.bound("controller.k").hi == (40.0,)
    assert space.bound("plant.u_max").lo == (6.0,) and space.bound("plant.u_max").hi == (12.0,)
    path = tmp_path / "narrowed.toml"
    path.write_text(TANK + '\n[synthesize]\ncontroller.k = [4.0, 8.0]\n"adaptation.gamma" = [50.0, 50.0]\n')
    from ncskit.design import load_design

    assert load_design(path).hash == tank.hash  # the table is not part of the design
    narrowed = space.narrowed(search_table(path))
    assert narrowed.bound("controller.k").lo == (4.0,) and "adaptation.gamma" not in narrowed.names()
    x = narrowed.vector(tank)
    assert narrowed.design(tank, x).adaptation.gamma == 50.0
    assert 4.0 <= narrowed.design(tank, x).controller.k <= 8.0


def test_the_search_reports_only_certified_designs_and_its_choice_recertifies(tank, local):
    assert len(local.candidates) == BUDGET
    assert local.found, [c.failed for c in local.candidates]
    for c in local.candidates:
        assert c.certified == (not c.failed)
        if not c.certified:
            assert c.score >= 1 and math.isnan(c.tracking_error) and c not in local.front
    assert local.front and all(c.certified for c in local.front)
    assert local.best.certified and min(c.score for c in local.candidates) == local.best.score
    fresh = certify(tank.with_(**local.best.changes))  # independently of the search's own evaluation
    assert fresh.passed and fresh.failed() == []
    assert local.design.hash == tank.with_(**local.best.changes).hash == local.certificate.design_hash


def test_a_failing_candidate_never_enters_the_front():
    good = Candidate(0, {}, True, (), -0.5, 0.3, 0.01, 100)
    failing = Candidate(1, {}, False, ("saturation_inactive",), 2.1, 0.01, math.nan, 10)
    worse = Candidate(2, {}, True, (), -0.4, 0.4, 0.02, 100)
    assert pareto_front([failing, good, worse]) == [good]
    assert pareto_front([failing]) == []


def test_the_same_seed_gives_the_same_front_on_a_dask_local_cluster(tank, space, local):
    distributed = pytest.importorskip("distributed", reason="distributed not installed (pip install 'ncskit[dask]')")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        remote = synthesize(tank, budget=BUDGET, seed=SEED, space=space, engine=Engine(client=client),
                            progress=False, delay_margins=False)
    assert "Dask cluster" in remote.engine
    assert [c.changes for c in remote.candidates] == [c.changes for c in local.candidates]
    assert [c.score for c in remote.candidates] == [c.score for c in local.candidates]
    assert remote.fingerprint() == local.fingerprint()


def test_the_front_table_has_one_row_per_member(local):
    lines = front_table(local).splitlines()
    assert lines[0].split()[:5] == ["#", "margin", "[ms]", "radius", "max|e|"]
    assert len(lines) == 2 + len(local.front)
    assert sum(line.startswith("*") for line in lines) == 1


def test_the_command_writes_the_design_and_certificate_and_refuses_to_overwrite(tank_file, tmp_path, capsys):
    out = tmp_path / "out"
    args = ["synthesize", str(tank_file), "--budget", "5", "--seed", "1", "--no-delay-margin", "--out", str(out)]
    status = main(args)
    printed = capsys.readouterr().out
    assert status == 0, printed
    assert "Pareto front" in printed and "re-certified: PASSED" in printed
    from ncskit.design import load_design
    from ncskit.verification import Certificate

    new = load_design(out / "tank_synthesized.toml")
    cert = Certificate.load(out / "tank_synthesized_cert.json", design=new)
    assert cert.passed and cert.design_hash == new.hash
    assert (out / "tank_synthesis.png").is_file() and (out / "tank_synthesis.pdf").is_file()
    # a file ncskit did not write is refused before any work, in one line
    other = tmp_path / "other"
    other.mkdir()
    (other / "tank_synthesized.toml").write_text("mine")
    assert main([*args[:-1], str(other)]) == 2
    err = capsys.readouterr().err.strip()
    assert "refusing to overwrite" in err and len(err.splitlines()) == 1
    assert (other / "tank_synthesized.toml").read_text() == "mine"
