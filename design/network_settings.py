"""The ``[network]`` table of a design file: bounded time-varying delays and packet loss on each channel.

The delays of ``[timing]`` (T_sc, T_ca) are the nominal, smallest ones; ``[network]`` lets each packet take
longer, up to a bound, and lets packets be lost. The random processes themselves (seeded realisations) are
``ncskit.simulation.network``; the controller sizes its buffers by the bounds given here
(``design.closed_loop``, ``networked=True``). A design without ``[network]`` has a network of constant delays
and no loss, and its file and hash are those it had before the table existed.

The Gilbert-Elliott (bursty) loss is given by its mean loss rate p and its mean burst length L (packets): the
chain leaves the bad state with probability p_bg = 1/L and enters it with p_gb = p p_bg / (1 - p), so that
the stationary share of the bad state, where every packet is lost, is p (``gilbert_elliott_rates``).
"""
from __future__ import annotations

from dataclasses import dataclass

from .settings import _Settings, _scalar

__all__ = ["NetworkSettings", "LOSS_MODELS", "probability", "gilbert_elliott_rates"]

LOSS_MODELS = ("bernoulli", "gilbert_elliott")
"""The loss models of ``network.loss_model``: independent (Bernoulli) or bursty (Gilbert-Elliott) loss."""


def probability(name: str, value) -> float:
    """``value`` as a probability, or a one-line ``ValueError`` naming ``name``.

    Parameters
    ----------
    name : str
        The parameter's name in messages.
    value : float
        The value to check.

    Returns
    -------
    float
        ``value`` in [0, 1].

    Examples
    --------
    >>> probability("network.sc_loss", 0.1)
    0.1
    >>> probability("network.sc_loss", 1.5)
    Traceback (most recent call last):
    ...
    ValueError: network.sc_loss = 1.5: a probability must be in [0, 1]
    """
    v = _scalar(name, value)
    if not 0.0 <= v <= 1.0:
        raise ValueError(f"{name} = {value!r}: a probability must be in [0, 1]")
    return v


def gilbert_elliott_rates(rate: float, burst: float, name: str = "loss") -> tuple[float, float]:
    """The transition probabilities (p_gb, p_bg) of a Gilbert-Elliott chain with mean loss ``rate``.

    Every packet is lost in the bad state and none in the good one; a burst lasts ``burst`` packets on
    average (p_bg = 1 / burst) and the chain is in the bad state a share ``rate`` of the time.

    Parameters
    ----------
    rate : float
        The mean loss rate p, in [0, 1).
    burst : float
        The mean burst length L in packets (>= 1).
    name : str
        The loss parameter's name in messages.

    Returns
    -------
    (float, float)
        p_gb (good to bad) and p_bg (bad to good).

    Examples
    --------
    >>> gilbert_elliott_rates(0.2, 4.0)
    (0.0625, 0.25)
    """
    rate = probability(name, rate)
    burst = _scalar("network.burst", burst)
    if burst < 1.0:
        raise ValueError(f"network.burst = {burst!r}: a mean burst length must be >= 1 packet")
    p_bg = 1.0 / burst
    if rate == 1.0:
        raise ValueError(f"{name} = 1.0: a Gilbert-Elliott chain with mean burst {burst:g} cannot lose every packet")
    p_gb = rate * p_bg / (1.0 - rate)
    if p_gb > 1.0 + 1e-12:  # (the largest rate, burst / (burst + 1), rounds to just above 1)
        raise ValueError(f"{name} = {rate!r}: with mean burst network.burst = {burst:g} the chain would need "
                         f"p_gb = {p_gb:.6g} > 1 (need {name} <= {burst / (burst + 1):.6g})")
    return min(p_gb, 1.0), p_bg


@dataclass(frozen=True)
class NetworkSettings(_Settings):
    """Bounded time-varying delays and packet loss on both channels (section ``[network]``).

    Each packet's delay is drawn uniformly among the multiples of h from the nominal delay of ``[timing]``
    to the bound; the receiver keeps the newest packet (by time stamp) and discards an older one that arrives
    after it. A lost or late measurement leaves the observer open loop; a lost or late control leaves the
    actuator holding its last input.

    Parameters
    ----------
    T_sc_max, T_ca_max : float, optional
        The largest sensor-to-controller and controller-to-actuator delays [s]: integer multiples of h, at least
        ``timing.T_sc`` and ``timing.T_ca`` (checked by ``Design``). Default: the nominal delay (constant).
    sc_loss, ca_loss : float
        The loss rate of each channel, in [0, 1].
    loss_model : {"bernoulli", "gilbert_elliott"}
        Independent losses, or bursty ones of mean length ``burst``.
    burst : float
        The mean length of a loss burst in packets (``"gilbert_elliott"`` only; >= 1).

    Examples
    --------
    >>> NetworkSettings(T_sc_max=0.06, sc_loss=0.1).to_dict()
    {'T_sc_max': 0.06, 'sc_loss': 0.1}
    >>> NetworkSettings(ca_loss=-0.1)
    Traceback (most recent call last):
    ...
    ValueError: network.ca_loss = -0.1: a probability must be in [0, 1]
    """

    section = "network"
    omit_default = frozenset({"sc_loss", "ca_loss", "loss_model", "burst"})
    T_sc_max: float | None = None
    T_ca_max: float | None = None
    sc_loss: float = 0.0
    ca_loss: float = 0.0
    loss_model: str = "bernoulli"
    burst: float = 4.0

    def __post_init__(self):
        for name in ("T_sc_max", "T_ca_max"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _scalar(f"network.{name}", value, nonneg=True))
        for name in ("sc_loss", "ca_loss"):
            object.__setattr__(self, name, probability(f"network.{name}", getattr(self, name)))
        if self.loss_model not in LOSS_MODELS:
            raise ValueError(f"network.loss_model = {self.loss_model!r}: must be one of {LOSS_MODELS}")
        object.__setattr__(self, "burst", _scalar("network.burst", self.burst))
        if self.loss_model == "gilbert_elliott":
            for name in ("sc_loss", "ca_loss"):
                gilbert_elliott_rates(getattr(self, name), self.burst, f"network.{name}")
        elif self.burst != 4.0:
            raise ValueError(f"network.burst = {self.burst!r}: only with loss_model = 'gilbert_elliott'")

    def bound_samples(self, timing) -> tuple[int, int]:
        """The delay bounds in samples (sensor, actuator), checked against ``timing``.

        Parameters
        ----------
        timing : TimingSettings
            The design's nominal delays and h.

        Returns
        -------
        (int, int)
            A_sc = T_sc_max / h and A_ca = T_ca_max / h.

        Examples
        --------
        >>> from ncskit.design.settings import TimingSettings
        >>> NetworkSettings(T_sc_max=0.06).bound_samples(TimingSettings(h=0.001, T=0.05))
        (60, 50)
        """
        out = []
        for name, nominal, nominal_name in (("T_sc_max", timing.m_sc, "T_sc"), ("T_ca_max", timing.m_ca, "T_ca")):
            value = getattr(self, name)
            if value is None:
                out.append(nominal)
                continue
            ratio = value / timing.h
            if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or (value > 0 and round(ratio) < 1):
                raise ValueError(f"network.{name} = {value!r}: not an integer multiple of h = {timing.h!r} "
                                 f"({name}/h = {ratio:.12g})")
            if round(ratio) < nominal:
                raise ValueError(f"network.{name} = {value!r}: below the nominal delay timing.{nominal_name} = "
                                 f"{nominal * timing.h:.12g} (the bound is the largest delay)")
            out.append(int(round(ratio)))
        return out[0], out[1]

    @property
    def lossy(self) -> bool:
        """Some packets may be lost."""
        return self.sc_loss > 0 or self.ca_loss > 0

