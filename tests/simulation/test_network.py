"""The network models: validated settings, seeded realisations with time stamps, and the time-stamped loop."""
from __future__ import annotations

import numpy as np
import pytest

from ncskit.design import load_design, pendulum_design, save_design
from ncskit.design.network_settings import NetworkSettings
from ncskit.simulation import simulate
from ncskit.simulation.network import (
    BernoulliLoss,
    BoundedDelay,
    Channel,
    GilbertElliottLoss,
    NetworkModel,
    NetworkRealisation,
    newest_packets,
)

T_FINAL = 0.6  # samples enough to pass the 50-sample delays several times


@pytest.fixture(scope="module")
def design():
    return pendulum_design()


@pytest.mark.parametrize("table, name", [
    ({"T_sc_max": -0.01}, "network.T_sc_max"),
    ({"T_ca_max": 0.0605}, "network.T_ca_max"),
    ({"T_sc_max": 0.04}, "network.T_sc_max"),
    ({"sc_loss": 1.5}, "network.sc_loss"),
    ({"ca_loss": -0.1}, "network.ca_loss"),
    ({"loss_model": "markov"}, "network.loss_model"),
    ({"loss_model": "gilbert_elliott", "sc_loss": 0.9}, "network.sc_loss"),
    ({"loss_model": "gilbert_elliott", "burst": 0.5}, "network.burst"),
    ({"burst": 2.0}, "network.burst"),
    ({"jitter": 0.1}, "jitter"),
])
def test_impossible_settings_are_one_line_errors_naming_the_parameter(design, table, name):
    with pytest.raises(ValueError) as err:
        design.with_(network=table)
    message = str(err.value)
    assert name in message and "\n" not in message


def test_a_network_needs_the_filled_start_up(design):
    with pytest.raises(ValueError, match="timing.startup"):
        design.with_(timing={"startup": "hold"}, network={})


@pytest.mark.parametrize("build, name", [
    (lambda: BoundedDelay(-1, 2), "nominal"),
    (lambda: BoundedDelay(3, 2), "bound"),
    (lambda: BoundedDelay(1, 2.5), "bound"),
    (lambda: BernoulliLoss(1.01), "p"),
    (lambda: GilbertElliottLoss(0.1, 2.0), "p_bg"),
    (lambda: GilbertElliottLoss(0.1, 0.5, loss_bad=-1), "loss_bad"),
    (lambda: GilbertElliottLoss.from_rate(0.5, 0.2), "network.burst"),
    (lambda: Channel(BoundedDelay(1, 1), 0.1), "loss"),
    (lambda: NetworkRealisation(np.zeros(3), np.ones(3), np.zeros(2), np.ones(3)), "actuator_age"),
    (lambda: NetworkRealisation(-np.ones(3), np.ones(3), np.zeros(3), np.ones(3)), "sensor_age"),
])
def test_model_objects_validate_their_settings(build, name):
    with pytest.raises(ValueError, match=name):
        build()


def test_realisations_are_reproducible_per_seed(design):
    model = NetworkModel.from_design(design.with_(network={"T_sc_max": 0.06, "T_ca_max": 0.07, "sc_loss": 0.2,
                                                           "ca_loss": 0.1, "loss_model": "gilbert_elliott"}))
    a, b, c = model.realise(3000, seed=4), model.realise(3000, seed=4), model.realise(3000, seed=5)
    for name in ("sensor_age", "sensor_new", "actuator_age", "actuator_new"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.sensor_age, c.sensor_age)
    assert a.sensor_age[a.sensor_new].min() >= 50 and a.sensor_age[a.sensor_new].max() <= 60
    assert a.actuator_age[a.actuator_new].min() >= 50 and a.actuator_age[a.actuator_new].max() <= 70


def test_gilbert_elliott_has_its_mean_rate_and_bursts():
    ge = GilbertElliottLoss.from_rate(0.2, burst=4.0)
    lost = ge.sample(40000, np.random.default_rng(0))
    assert abs(lost.mean() - 0.2) < 0.03
    edges = np.flatnonzero(np.diff(np.concatenate([[0], lost.astype(int), [0]])))
    bursts = edges[1::2] - edges[::2]
    assert 3.3 < bursts.mean() < 4.7  # Bernoulli loss of the same rate has bursts of 1.25 on average
    independent = BernoulliLoss(0.2).sample(40000, np.random.default_rng(0))
    edges = np.flatnonzero(np.diff(np.concatenate([[0], independent.astype(int), [0]])))
    assert (edges[1::2] - edges[::2]).mean() < 1.5


def test_the_receiver_keeps_the_newest_and_discards_older_packets():
    # packet 0 takes 3 steps, packet 1 one step: 1 arrives at step 2, 0 at step 3 (older: discarded)
    age, new = newest_packets([3, 1, 5, 5, 0], [False] * 5, 1)
    assert new.tolist() == [True, False, True, False, True]
    assert age.tolist() == [1, 2, 1, 2, 0]  # step 3 still holds packet 1 (age 2), not packet 0
    # a lost packet is never received: the age grows until a newer one arrives
    age, new = newest_packets([1, 1, 1, 1, 1], [False, True, True, False, False], 1)
    assert age.tolist() == [1, 1, 2, 3, 1] and new.tolist() == [True, True, False, False, True]


def test_a_zero_loss_zero_jitter_network_reproduces_the_plain_run_exactly(design):
    plain = simulate(design, t_final=T_FINAL)
    for net in ({}, {"T_sc_max": 0.05, "T_ca_max": 0.05}):
        run = simulate(design.with_(network=net), t_final=T_FINAL)
        assert np.array_equal(run.x, plain.x) and np.array_equal(run.u, plain.u)
        assert np.array_equal(run.xi_hat, plain.xi_hat)


def test_the_time_stamped_controller_with_nominal_ages_is_the_plain_controller(design):
    # sized for delays up to 60 ms but every packet on time: the catch-up and head stretches have length 0
    jittery = design.with_(network={"T_sc_max": 0.06, "T_ca_max": 0.06})
    N = round(T_FINAL / design.timing.h)
    on_time = simulate(jittery, t_final=T_FINAL, network=NetworkRealisation.constant(N, 50, 50))
    plain = simulate(design, t_final=T_FINAL)
    assert np.array_equal(on_time.x, plain.x) and np.array_equal(on_time.x_p, plain.x_p)


def test_sensor_loss_is_the_dropped_sample_path(design):
    lossy = design.with_(network={"sc_loss": 0.2})
    run = simulate(lossy, t_final=T_FINAL)
    assert 0.1 < run.network.sensor_loss < 0.3
    dropped = simulate(design, t_final=T_FINAL, valid=run.network.sensor_new)
    assert np.array_equal(run.x, dropped.x) and np.array_equal(run.y_tilde, dropped.y_tilde)


def test_the_actuator_holds_its_last_input_and_applies_the_newest_control(design):
    N = round(T_FINAL / design.timing.h)
    rng = np.random.default_rng(2)
    late = design.with_(network={"T_ca_max": 0.055})
    age = rng.integers(50, 56, N)
    new = rng.random(N) > 0.3
    real = NetworkRealisation(np.full(N, 50), np.ones(N, bool), age, new)
    run = simulate(late, t_final=T_FINAL, network=real)
    k = np.arange(N)
    held = ~new
    held[0] = False
    assert np.array_equal(run.u_applied[k[held]], run.u_applied[k[held] - 1])
    fresh = new & (k >= age)
    assert np.array_equal(run.u_applied[fresh], run.u[k[fresh] - age[fresh]])
    assert np.all(run.u_applied[new & (k < age)] == 0.0)  # the controls before t = 0 are 0


def test_the_controller_uses_the_measurement_of_the_packets_time_stamp(design):
    jittery = design.with_(network={"T_sc_max": 0.058})
    run = simulate(jittery, t_final=T_FINAL)
    net = run.network
    k = np.arange(net.steps)
    use = net.sensor_new & (k >= net.sensor_age)
    assert len(set(net.sensor_age[net.sensor_new])) > 3
    assert np.array_equal(run.y_m[use], run.x[k[use] - net.sensor_age[use], 0])


def test_a_realisation_that_does_not_fit_the_design_is_refused(design):
    N = round(T_FINAL / design.timing.h)
    with pytest.raises(ValueError, match="sensor_age"):
        simulate(design.with_(network={}), t_final=T_FINAL, network=NetworkRealisation.constant(N, 51, 50))
    with pytest.raises(ValueError, match="steps"):
        simulate(design, t_final=T_FINAL, network=NetworkRealisation.constant(N - 1, 50, 50))
    with pytest.raises(ValueError, match="valid"):
        simulate(design, t_final=T_FINAL, network=NetworkRealisation.constant(N, 50, 50), valid=np.ones(N))


def test_the_network_table_round_trips_and_leaves_other_files_alone(design, tmp_path):
    assert "network" not in design.to_dict()
    net = design.with_(network={"T_sc_max": 0.06, "sc_loss": 0.1, "ca_loss": 0.05, "loss_model": "gilbert_elliott",
                                "burst": 3.0})
    assert net.hash != design.hash and net.with_(network=None).hash == design.hash
    path = save_design(net, tmp_path / "net.toml")
    assert "[network]" in path.read_text()
    back = load_design(path)
    assert back == net and back.hash == net.hash
    assert back.network == NetworkSettings(T_sc_max=0.06, sc_loss=0.1, ca_loss=0.05, loss_model="gilbert_elliott",
                                           burst=3.0)
    plain = load_design(save_design(design, tmp_path / "plain.toml"))
    assert plain.network is None and "[network]" not in (tmp_path / "plain.toml").read_text()


def test_the_compiled_time_stamped_loop_is_the_python_loop(design):
    # CasADi's C of the time-stamped loop step (controller with the age input, both channels, plant), built by
    # gcc, against the virtual machine on a jittered, lossy realisation
    small = design.with_(timing={"T": 0.01}, predictor={"block": 10},
                         network={"T_sc_max": 0.014, "T_ca_max": 0.013, "sc_loss": 0.2, "ca_loss": 0.2,
                                  "loss_model": "gilbert_elliott", "burst": 2.0})
    vm = simulate(small, t_final=T_FINAL)
    c = simulate(small, t_final=T_FINAL, backend="compiled")
    assert len(set(vm.network.sensor_age[vm.network.sensor_new])) == 5 and vm.network.actuator_loss > 0.1
    assert np.array_equal(vm.x, c.x) and np.array_equal(vm.u, c.u) and np.array_equal(vm.x_p, c.x_p)


def test_the_monte_carlo_simulates_the_network(design):
    """Each run draws its own realisation (seeded by the run); an on-time network is the plain Monte Carlo, bit for
    bit; the runs are the ones ``simulate`` gives for the same x0, disturbance and realisation."""
    from ncskit.simulation.monte_carlo import monte_carlo, network_seed
    from ncskit.simulation.network import NetworkModel
    from ncskit.simulation.scenario import Disturbance

    on_time = design.with_(network={"T_sc_max": design.timing.sensor_delay, "T_ca_max": design.timing.actuator_delay})
    for backend in ("vm", "compiled"):
        plain = monte_carlo(design, 3, t_final=0.3, seed=4, backend=backend, progress=False)
        net = monte_carlo(on_time, 3, t_final=0.3, seed=4, backend=backend, progress=False)
        assert all(np.array_equal(plain.envelopes[k], net.envelopes[k], equal_nan=True) for k in plain.envelopes)
    lossy = design.with_(network={"T_sc_max": design.timing.sensor_delay + 0.01, "sc_loss": 0.2, "ca_loss": 0.2})
    mc = monte_carlo(lossy, 2, t_final=0.3, seed=4, backend="vm", progress=False, stride=1, chunk=10)
    again = monte_carlo(lossy, 2, t_final=0.3, seed=4, backend="vm", progress=False, stride=1, chunk=10, batch=1)
    assert all(np.array_equal(mc.envelopes[k], again.envelopes[k], equal_nan=True) for k in mc.envelopes)
    t = lossy.timing.sample_times(0.3)
    d = Disturbance("random", lossy.plant.b_d, 5.0).samples(t, int(mc.seeds[1]))
    real = NetworkModel.from_design(lossy).realise(t.size, network_seed(int(mc.seeds[1])))
    one = simulate(lossy, 0.3, x0=mc.x0[1], disturbance=d, network=real)
    assert real.sensor_loss > 0 and np.allclose(mc.envelopes["tracking"][1], one.tracking_norm, rtol=0, atol=0)
