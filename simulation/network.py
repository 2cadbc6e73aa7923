"""Seeded models of the network between sensor, controller and actuator, and their realisations.

Each channel (sensor to controller, controller to actuator) carries one time-stamped packet per sample. A
packet sent at step j takes a delay of d_j samples, drawn uniformly from [nominal, bound] (``BoundedDelay``),
or is lost (``BernoulliLoss``: independently; ``GilbertElliottLoss``: in bursts, a two-state Markov chain).
The receiver keeps the newest packet, by time stamp: a packet older than the newest one already received is
discarded. At step k the receiver therefore holds the packet of time stamp j_k = max{j : j + d_j <= k, not
lost}; its age is k - j_k, and it is new when j_k > j_{k-1}.

``NetworkModel.realise(N, seed)`` draws those ages and flags for a run of N samples (``NetworkRealisation``),
which ``simulate(design, ..., network=...)`` feeds to the time-stamped loop (``design.closed_loop``,
``networked=True``): a measurement that is not new leaves the observer open loop (the ``valid`` path) and its
age grows; a control that is not new leaves the actuator holding its last input. Before t = 0 the plant is at
rest and the packets of those times arrive with the nominal delays (the sensor line starts filled, as with
``timing.startup = "fill"``).

Everything here is empirical: the certificate covers constant delays only (``docs/theory.md``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ncskit.design.closed_loop import network_bounds
from ncskit.design.network_settings import gilbert_elliott_rates, probability

__all__ = ["BoundedDelay", "BernoulliLoss", "GilbertElliottLoss", "Channel", "NetworkModel", "NetworkRealisation",
           "newest_packets"]


def _samples(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} = {value!r}: must be an integer number of samples >= 0")
    return int(value)


@dataclass(frozen=True)
class BoundedDelay:
    """A packet delay drawn uniformly from the integers [nominal, bound] (in samples).

    Parameters
    ----------
    nominal : int
        The smallest delay, the design's nominal one (>= 0).
    bound : int
        The largest delay (>= nominal); ``bound == nominal`` is a constant delay.

    Examples
    --------
    >>> BoundedDelay(50, 60).sample(3, np.random.default_rng(0)).tolist()
    [59, 57, 55]
    >>> BoundedDelay(50, 40)
    Traceback (most recent call last):
    ...
    ValueError: bound = 40: below the nominal delay 50 samples
    """

    nominal: int
    bound: int

    def __post_init__(self):
        object.__setattr__(self, "nominal", _samples("nominal", self.nominal))
        object.__setattr__(self, "bound", _samples("bound", self.bound))
        if self.bound < self.nominal:
            raise ValueError(f"bound = {self.bound}: below the nominal delay {self.nominal} samples")

    def sample(self, N: int, rng: np.random.Generator) -> np.ndarray:
        """N delays in samples.

        Parameters
        ----------
        N : int
            Number of packets.
        rng : numpy.random.Generator

        Returns
        -------
        numpy.ndarray of int
        """
        if self.bound == self.nominal:
            return np.full(N, self.nominal)
        return rng.integers(self.nominal, self.bound + 1, size=N)


@dataclass(frozen=True)
class BernoulliLoss:
    """Each packet is lost independently with probability ``p``.

    Parameters
    ----------
    p : float
        The loss probability, in [0, 1].

    Examples
    --------
    >>> BernoulliLoss(0.5).sample(6, np.random.default_rng(1)).tolist()
    [False, False, True, False, True, True]
    >>> BernoulliLoss(1.2)
    Traceback (most recent call last):
    ...
    ValueError: p = 1.2: a probability must be in [0, 1]
    """

    p: float

    def __post_init__(self):
        object.__setattr__(self, "p", probability("p", self.p))

    @property
    def rate(self) -> float:
        """The mean loss rate, p."""
        return self.p

    def sample(self, N: int, rng: np.random.Generator) -> np.ndarray:
        """N loss flags (True: lost).

        Parameters
        ----------
        N : int
            Number of packets.
        rng : numpy.random.Generator

        Returns
        -------
        numpy.ndarray of bool
        """
        if self.p == 0.0:
            return np.zeros(N, dtype=bool)
        return rng.random(N) < self.p


@dataclass(frozen=True)
class GilbertElliottLoss:
    """Bursty loss: a two-state Markov chain (good, bad) with a loss probability in each state.

    Parameters
    ----------
    p_gb : float
        Probability of moving from the good state to the bad one at a packet, in [0, 1].
    p_bg : float
        Probability of moving from the bad state to the good one, in [0, 1].
    loss_good, loss_bad : float
        Loss probability in the good and in the bad state (default 0 and 1: the Gilbert model).

    Examples
    --------
    >>> ge = GilbertElliottLoss.from_rate(0.2, burst=4.0)
    >>> ge.p_gb, ge.p_bg, ge.rate
    (0.0625, 0.25, 0.2)
    >>> GilbertElliottLoss(p_gb=-0.1, p_bg=0.5)
    Traceback (most recent call last):
    ...
    ValueError: p_gb = -0.1: a probability must be in [0, 1]
    """

    p_gb: float
    p_bg: float
    loss_good: float = 0.0
    loss_bad: float = 1.0

    def __post_init__(self):
        for name in ("p_gb", "p_bg", "loss_good", "loss_bad"):
            object.__setattr__(self, name, probability(name, getattr(self, name)))

    @classmethod
    def from_rate(cls, rate: float, burst: float) -> "GilbertElliottLoss":
        """The Gilbert chain of mean loss ``rate`` and mean burst length ``burst`` packets.

        Parameters
        ----------
        rate : float
            Mean loss rate, in [0, 1).
        burst : float
            Mean burst length (>= 1).

        Returns
        -------
        GilbertElliottLoss
        """
        p_gb, p_bg = gilbert_elliott_rates(rate, burst, "rate")
        return cls(p_gb, p_bg)

    @property
    def bad_share(self) -> float:
        """The stationary probability of the bad state, p_gb / (p_gb + p_bg) (0 when the chain never moves)."""
        total = self.p_gb + self.p_bg
        return self.p_gb / total if total > 0 else 0.0

    @property
    def rate(self) -> float:
        """The stationary mean loss rate."""
        b = self.bad_share
        return (1.0 - b) * self.loss_good + b * self.loss_bad

    def sample(self, N: int, rng: np.random.Generator) -> np.ndarray:
        """N loss flags (True: lost), the chain started from its stationary distribution.

        Parameters
        ----------
        N : int
            Number of packets.
        rng : numpy.random.Generator

        Returns
        -------
        numpy.ndarray of bool
        """
        u = rng.random((2, N))
        bad = np.empty(N, dtype=bool)
        state = u[0, 0] < self.bad_share
        for j in range(N):
            if j:
                state = (u[0, j] >= self.p_bg) if state else (u[0, j] < self.p_gb)
            bad[j] = state
        return u[1] < np.where(bad, self.loss_bad, self.loss_good)


@dataclass(frozen=True)
class Channel:
    """One direction of the network: a bounded delay and a loss process.

    Parameters
    ----------
    delay : BoundedDelay
    loss : BernoulliLoss or GilbertElliottLoss

    Examples
    --------
    >>> Channel(BoundedDelay(2, 2), BernoulliLoss(0.0)).transmit(5, np.random.default_rng(0))
    (array([2, 2, 2, 2, 2]), array([ True,  True,  True,  True,  True]))
    """

    delay: BoundedDelay
    loss: object

    def __post_init__(self):
        if not isinstance(self.delay, BoundedDelay):
            raise ValueError(f"delay = {self.delay!r}: must be a BoundedDelay")
        if not isinstance(self.loss, (BernoulliLoss, GilbertElliottLoss)):
            raise ValueError(f"loss = {self.loss!r}: must be a BernoulliLoss or a GilbertElliottLoss")

    def transmit(self, N: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """The ages and the new-packet flags at the receiver over N steps (``newest_packets``).

        Parameters
        ----------
        N : int
            Steps (one packet sent per step).
        rng : numpy.random.Generator

        Returns
        -------
        (numpy.ndarray of int, numpy.ndarray of bool)
        """
        delays = self.delay.sample(N, rng)
        lost = self.loss.sample(N, rng)
        return newest_packets(delays, lost, self.delay.nominal)


def newest_packets(delays, lost, nominal: int) -> tuple[np.ndarray, np.ndarray]:
    """What a receiver that keeps the newest packet holds at each step.

    Packet j (sent at step j) arrives at step j + delays[j] unless ``lost[j]``; at step k the receiver holds
    the packet of the largest time stamp j_k that has arrived (an older packet arriving later is discarded).
    The packets sent before step 0 arrive with the ``nominal`` delay.

    Parameters
    ----------
    delays : array of int
        The delay of each packet in samples.
    lost : array of bool
        Lost packets.
    nominal : int
        The delay of the packets sent before step 0.

    Returns
    -------
    age : numpy.ndarray of int
        k - j_k.
    new : numpy.ndarray of bool
        j_k > j_{k-1} (at step 0: a packet has arrived).

    Examples
    --------
    >>> age, new = newest_packets([2, 0, 0, 0], [False, False, True, False], 1)
    >>> age.tolist(), new.tolist()
    ([1, 0, 1, 0], [True, True, False, True])
    """
    delays = np.asarray(delays, dtype=np.int64)
    lost = np.asarray(lost, dtype=bool)
    N = delays.size
    k = np.arange(N)
    newest = np.full(N, np.iinfo(np.int64).min)
    early = k < nominal
    newest[early] = k[early] - nominal  # the rest before t = 0
    arrival = k + delays
    ok = ~lost & (arrival < N)
    np.maximum.at(newest, arrival[ok], k[ok])
    newest = np.maximum.accumulate(newest)
    previous = np.concatenate([[np.iinfo(np.int64).min], newest[:-1]])
    new = newest > previous
    # before any packet (nominal 0 and packet 0 lost) the receiver holds the rest value y(0): age k + 1
    age = np.where(newest == np.iinfo(np.int64).min, k + 1, k - newest)
    return age, new


@dataclass(frozen=True)
class NetworkRealisation:
    """One drawn network: per step, the ages and new-packet flags at the controller and at the actuator.

    Parameters
    ----------
    sensor_age : (N,) array of int
        Age in samples of the newest measurement the controller holds at step k.
    sensor_new : (N,) array of bool
        That measurement arrived at step k (else the observer runs open loop).
    actuator_age : (N,) array of int
        Age in samples of the newest control the actuator holds at step k.
    actuator_new : (N,) array of bool
        That control arrived at step k (else the actuator holds its last input).

    Examples
    --------
    >>> r = NetworkRealisation.constant(4, 2, 3)
    >>> r.sensor_age.tolist(), bool(r.actuator_new.all()), r.steps
    ([2, 2, 2, 2], True, 4)
    """

    sensor_age: np.ndarray
    sensor_new: np.ndarray
    actuator_age: np.ndarray
    actuator_new: np.ndarray

    def __post_init__(self):
        N = None
        for name in ("sensor_age", "sensor_new", "actuator_age", "actuator_new"):
            value = np.asarray(getattr(self, name))
            if value.ndim != 1 or (N is not None and value.size != N):
                raise ValueError(f"{name}: need one entry per step ({N if N is not None else 'N'}), got shape "
                                 f"{value.shape}")
            N = value.size
            if name.endswith("_age"):
                if not (np.issubdtype(value.dtype, np.integer) or np.all(value == np.round(value))) \
                        or np.any(value < 0):
                    raise ValueError(f"{name}: ages must be whole numbers of samples >= 0")
                value = value.astype(np.int64)
            else:
                value = value.astype(bool)
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def constant(cls, N: int, m_sc: int, m_ca: int) -> "NetworkRealisation":
        """The network of constant delays m_sc and m_ca without loss (the loop without ``[network]``).

        Parameters
        ----------
        N : int
            Steps.
        m_sc, m_ca : int
            Delays in samples.

        Returns
        -------
        NetworkRealisation
        """
        return cls(np.full(N, m_sc), np.ones(N, bool), np.full(N, m_ca), np.ones(N, bool))

    @property
    def steps(self) -> int:
        """N, the number of steps."""
        return int(self.sensor_age.size)

    def rows(self) -> np.ndarray:
        """The rows ``NETWORK_ROWS`` of the time-stamped loop step, (4, N) floats.

        Returns
        -------
        numpy.ndarray
        """
        return np.vstack([self.sensor_age, self.sensor_new, self.actuator_age, self.actuator_new]).astype(float)

    def check(self, design, N: int) -> None:
        """Raise ``ValueError`` unless the realisation fits ``design`` and a run of N steps.

        A new packet's age must lie between the nominal delay and the bound of its channel.

        Parameters
        ----------
        design : Design
        N : int
            The run's samples.

        Returns
        -------
        None
        """
        if self.steps != N:
            raise ValueError(f"network: the realisation has {self.steps} steps; the run has {N}")
        tm = design.timing
        for name, age, new, lo, hi in (("sensor_age", self.sensor_age, self.sensor_new, tm.m_sc,
                                        network_bounds(design)[0]),
                                       ("actuator_age", self.actuator_age, self.actuator_new, tm.m_ca,
                                        network_bounds(design)[1])):
            got = age[new]
            if got.size and (got.min() < lo or got.max() > hi):
                raise ValueError(f"network.{name}: a new packet's age must be in [{lo}, {hi}] samples (the nominal "
                                 f"delay and the bound of the design), got [{got.min()}, {got.max()}]")

    @property
    def sensor_loss(self) -> float:
        """The share of steps without a new measurement."""
        return float(1.0 - self.sensor_new.mean()) if self.steps else 0.0

    @property
    def actuator_loss(self) -> float:
        """The share of steps without a new control."""
        return float(1.0 - self.actuator_new.mean()) if self.steps else 0.0


@dataclass(frozen=True)
class NetworkModel:
    """Both channels of the network; ``realise`` draws a run's ages and flags from a seed.

    Parameters
    ----------
    sensor : Channel
        Sensor to controller.
    actuator : Channel
        Controller to actuator.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(network={"T_sc_max": 0.06, "sc_loss": 0.1})
    >>> model = NetworkModel.from_design(d)
    >>> r = model.realise(2000, seed=1)
    >>> int(r.sensor_age[r.sensor_new].max()) <= 60, r.actuator_age.tolist()[:3]
    (True, [50, 50, 50])
    >>> np.array_equal(model.realise(2000, seed=1).sensor_age, r.sensor_age)
    True
    """

    sensor: Channel
    actuator: Channel

    def __post_init__(self):
        for name in ("sensor", "actuator"):
            if not isinstance(getattr(self, name), Channel):
                raise ValueError(f"{name} = {getattr(self, name)!r}: must be a Channel")

    @classmethod
    def from_design(cls, design) -> "NetworkModel":
        """The network of ``design.network`` (constant delays and no loss without a ``[network]`` table).

        Parameters
        ----------
        design : Design

        Returns
        -------
        NetworkModel
        """
        A_sc, A_ca = network_bounds(design)
        net = design.network
        tm = design.timing

        def loss(rate):
            if net is not None and net.loss_model == "gilbert_elliott":
                return GilbertElliottLoss.from_rate(rate, net.burst)
            return BernoulliLoss(rate)

        sc_loss, ca_loss = (0.0, 0.0) if net is None else (net.sc_loss, net.ca_loss)
        return cls(Channel(BoundedDelay(tm.m_sc, A_sc), loss(sc_loss)),
                   Channel(BoundedDelay(tm.m_ca, A_ca), loss(ca_loss)))

    def realise(self, N: int, seed: int = 0) -> NetworkRealisation:
        """The ages and flags of a run of N samples, the same for the same seed.

        Parameters
        ----------
        N : int
            Steps (>= 1).
        seed : int
            Seed of the draws (each channel has its own stream, so changing one channel's settings does not
            change the other's draws).

        Returns
        -------
        NetworkRealisation
        """
        if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
            raise ValueError(f"N = {N!r}: need an integer number of steps >= 1")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed = {seed!r}: need an integer >= 0")
        sensor, actuator = (np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(2))
        s_age, s_new = self.sensor.transmit(int(N), sensor)
        a_age, a_new = self.actuator.transmit(int(N), actuator)
        return NetworkRealisation(s_age, s_new, a_age, a_new)
