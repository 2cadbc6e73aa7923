"""The predictor registry: every ``predictor.kind`` a design can name, defined in one entry each.

A predictor estimates x_p = x(t_k + T_ca), the state the plant has when the control computed at t_k lands.
Each kind (``PredictorKind``) declares

- ``predict``: x_p from what the controller knows at step k (``PredictorStep``);
- ``state_fields``, ``update``, ``initial``: the controller-state fields it keeps for itself (stored after
  the shared fields, see ``design.layout``), their values at step k + 1 and at rest;
- ``covered`` / ``reason``: whether Theorems 1-2 cover it, and if not why (the certificate's
  ``covered_by_proof`` check reports the reason);
- ``label``: the name shown in tables; ``baseline``: whether ``simulation.baselines`` runs it;
- ``oracle``: the kind uses the plant's own f and g instead of the NN model and learns no weights (a
  comparison, not a controller).

The shipped kinds:

======================  ============================================================================
kind                    x_p
======================  ============================================================================
``rollout``             Z(M h): the NN model integrated over the horizon M h = T_sc + T_ca from xi_hat
                        with the stored inputs, in blocks of r = ``predictor.block`` samples (each
                        ``rk4_substeps`` RK4 steps over r h, with the mean input of its samples); the
                        analysed form. With a disturbance estimate, b d_hat_c is added to the model
                        over the whole horizon.
``rollout_innovation``  the same with L y~ added to the model over the whole horizon
``smith``               z_k + xi_hat - z_{k-M}, z the delay-free NN model driven by u (field ``zbuf``)
``none``                xi_hat (no delay compensation)
``true_model``          the rollout of the plant's own f, g (oracle baseline)
======================  ============================================================================

A new kind is one ``register_predictor(PredictorKind(...))`` call; nothing else needs to change.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from .model import NNModel, TrueModel, _e_n, rk4

__all__ = [
    "PredictorStep",
    "PredictorKind",
    "register_predictor",
    "unregister_predictor",
    "predictor_kind",
    "predictor_kinds",
    "registered_predictors",
    "rollout",
    "rollout_blocks",
]


@dataclass(frozen=True)
class PredictorStep:
    """What a predictor sees at controller step k (symbolic CasADi expressions).

    Parameters
    ----------
    design : Design
        The design being built.
    model : NNModel or TrueModel
        The controller's model (``TrueModel`` for an oracle kind).
    xi_hat : SX column
        The observer estimate of x(t_k - T_sc).
    u_chrono : list of SX
        The stored controls in time order, [u_{k-M}, ..., u_{k-1}] (empty when M = 0).
    y_tilde : SX
        The innovation y_m - c^T xi_hat (0 for a dropped sample).
    fields : dict
        The predictor's own state fields at step k, name -> SX column.
    d_hat : SX, optional
        The clipped disturbance estimate d_hat_c (None without a disturbance estimate).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(timing={"T": 0.0})
    >>> xi = ca.SX.sym("xi", 2)
    >>> step = PredictorStep(d, NNModel(d, ca.DM(d.prior)), xi, [], ca.SX(0), {})
    >>> predictor_kind("none").predict(step) is xi
    True
    """

    design: object
    model: object
    xi_hat: object
    u_chrono: list
    y_tilde: object
    fields: dict
    d_hat: object = None


def _no_fields(design) -> tuple:
    """No state fields of its own (the default ``PredictorKind.state_fields``).

    Parameters
    ----------
    design : Design

    Returns
    -------
    tuple
        Empty.
    """
    return ()


def _no_update(step: PredictorStep, u) -> dict:
    """Nothing to update (the default ``PredictorKind.update``).

    Parameters
    ----------
    step : PredictorStep
    u : SX
        The control of step k.

    Returns
    -------
    dict
        Empty.
    """
    return {}


def _no_initial(design, xhat0) -> dict:
    """Nothing to initialise (the default ``PredictorKind.initial``).

    Parameters
    ----------
    design : Design
    xhat0 : array
        The initial estimate.

    Returns
    -------
    dict
        Empty.
    """
    return {}


@dataclass(frozen=True)
class PredictorKind:
    """One predictor kind: its prediction, its own state, its proof coverage and its label.

    Parameters
    ----------
    name : str
        The value of ``predictor.kind`` in a design.
    label : str
        The human name shown in tables (baselines, demo, benchmarks).
    predict : callable
        ``predict(step: PredictorStep) -> SX`` column of length n, the prediction x_p.
    covered : bool
        Theorems 1-2 cover this kind.
    reason : str
        Why it is not covered (required when ``covered`` is False).
    baseline : bool
        ``simulation.baselines`` runs this kind as one of the compared methods.
    oracle : bool
        Observer, prediction and control law use the plant's own f and g and no weights are learned.
    state_fields : callable
        ``state_fields(design) -> tuple of (name, size)``: the kind's own controller-state fields.
    update : callable
        ``update(step: PredictorStep, u) -> dict`` name -> SX: the values of its fields at step k + 1
        (``u`` is the control of step k).
    initial : callable
        ``initial(design, xhat0) -> dict`` name -> array: the values of its fields at rest.

    Examples
    --------
    >>> hold = PredictorKind("hold", "hold xi_hat", predict=lambda step: step.xi_hat, reason="toy")
    >>> hold.covered, hold.oracle
    (False, False)
    """

    name: str
    label: str
    predict: Callable
    covered: bool = False
    reason: str = ""
    baseline: bool = False
    oracle: bool = False
    state_fields: Callable = _no_fields
    update: Callable = _no_update
    initial: Callable = _no_initial

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"predictor kind name = {self.name!r}: must be an identifier")
        if not self.covered and not self.reason:
            raise ValueError(f"predictor kind {self.name!r}: give the reason it is not covered by the proofs")

    def model(self, design, W):
        """The controller's model for this kind.

        Parameters
        ----------
        design : Design
        W : SX column
            The weights W_hat (ignored by an oracle kind).

        Returns
        -------
        NNModel or TrueModel
        """
        return TrueModel(design) if self.oracle else NNModel(design, W)


def rollout_blocks(design) -> int:
    """The number of rollout blocks over the horizon, M / ``predictor.block`` (0 without a horizon).

    Parameters
    ----------
    design : Design

    Returns
    -------
    int

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> rollout_blocks(pendulum_design())
    5
    """
    return design.timing.M // design.predictor.block


def rollout(design, model, z0, u_chrono, extra=None):
    """Integrate ``model`` from ``z0`` over the stored inputs in blocks of ``predictor.block`` samples.

    Block j covers r = ``predictor.block`` samples with the mean of their inputs held, in
    ``timing.rk4_substeps`` RK4 steps over r h.

    Parameters
    ----------
    design : Design
    model : NNModel or TrueModel
    z0 : SX column
        Initial state (xi_hat).
    u_chrono : list of SX
        Inputs in time order [u_{k-M}, ..., u_{k-1}]; empty gives ``z0``.
    extra : SX column, optional
        Added to the model's right-hand side over the whole horizon (the held innovation, the disturbance
        estimate).

    Returns
    -------
    SX column
        Z(M h).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> z0 = ca.SX.sym("z", 2)
    >>> rollout(d, NNModel(d, ca.DM(d.prior)), z0, []) is z0
    True
    """
    M = len(u_chrono)
    if M == 0:
        return z0
    r = design.predictor.block
    steps = M // r
    h = design.timing.h
    z = z0
    for j in range(steps):
        u_bar = sum(u_chrono[j * r:(j + 1) * r]) / r
        held = model.held(u_bar)
        f = held if extra is None else (lambda x, held=held: held(x) + extra)
        z = rk4(f, z, r * h, design.timing.rk4_substeps)
    return z


def _disturbance_input(step: PredictorStep):
    """b d_hat_c, the held disturbance estimate on the model's last coordinate (None without one)."""
    if step.d_hat is None:
        return None
    return _e_n(step.design.n) * step.d_hat


def _rollout(step: PredictorStep):
    return rollout(step.design, step.model, step.xi_hat, step.u_chrono, extra=_disturbance_input(step))


def _rollout_innovation(step: PredictorStep):
    extra = ca.DM(step.design.output_injection) * step.y_tilde
    d = _disturbance_input(step)
    return rollout(step.design, step.model, step.xi_hat, step.u_chrono, extra=extra if d is None else extra + d)


def _smith_fields(design) -> tuple:
    return (("zbuf", (design.timing.M + 1) * design.n),)


def _zbuf(step: PredictorStep):
    """[z_k, z_{k-1}, ..., z_{k-M}] as an n x (M+1) matrix."""
    return ca.reshape(step.fields["zbuf"], step.design.n, step.design.timing.M + 1)


def _smith_predict(step: PredictorStep):
    zbuf = _zbuf(step)
    return zbuf[:, 0] + step.xi_hat - zbuf[:, step.design.timing.M]


def _smith_update(step: PredictorStep, u) -> dict:
    """z_{k+1} = RK4_h of the delay-free model driven by u_k, shifted in front of the buffer."""
    zbuf = _zbuf(step)
    timing = step.design.timing
    z_next = rk4(step.model.held(u), zbuf[:, 0], timing.h, timing.rk4_substeps)
    return {"zbuf": ca.horzcat(z_next, zbuf[:, : timing.M])}


def _smith_initial(design, xhat0) -> dict:
    """The delay-free model at rest at the initial estimate: every z_j = xhat0."""
    return {"zbuf": np.tile(xhat0, design.timing.M + 1)}


_REGISTRY: dict[str, PredictorKind] = {}


def register_predictor(kind: PredictorKind, replace: bool = False) -> PredictorKind:
    """Make ``kind`` available as ``predictor.kind = kind.name``.

    Parameters
    ----------
    kind : PredictorKind
    replace : bool
        Allow replacing a kind of the same name (otherwise ``ValueError``).

    Returns
    -------
    PredictorKind
        ``kind``.

    Examples
    --------
    >>> k = register_predictor(PredictorKind("hold_doc", "hold", predict=lambda s: s.xi_hat, reason="toy"))
    >>> "hold_doc" in registered_predictors()
    True
    >>> unregister_predictor("hold_doc")
    """
    if not isinstance(kind, PredictorKind):
        raise ValueError(f"register_predictor: {kind!r} is not a PredictorKind")
    if kind.name in _REGISTRY and not replace:
        raise ValueError(f"predictor kind {kind.name!r} is already registered (pass replace=True to replace it)")
    _REGISTRY[kind.name] = kind
    return kind


def unregister_predictor(name: str) -> None:
    """Remove the kind ``name`` from the registry.

    Parameters
    ----------
    name : str
        A registered kind.

    Returns
    -------
    None

    Examples
    --------
    >>> _ = register_predictor(PredictorKind("gone", "gone", predict=lambda s: s.xi_hat, reason="toy"))
    >>> unregister_predictor("gone")
    >>> "gone" in registered_predictors()
    False
    """
    if name not in _REGISTRY:
        raise ValueError(f"predictor.kind = {name!r}: not registered; known: {registered_predictors()!r}")
    del _REGISTRY[name]


def registered_predictors() -> tuple[str, ...]:
    """The names of every registered kind, in registration order.

    Returns
    -------
    tuple of str

    Examples
    --------
    >>> registered_predictors()[:2]
    ('rollout', 'rollout_innovation')
    """
    return tuple(_REGISTRY)


def predictor_kinds() -> tuple[PredictorKind, ...]:
    """Every registered kind, in registration order.

    Returns
    -------
    tuple of PredictorKind

    Examples
    --------
    >>> [k.label for k in predictor_kinds() if k.covered]
    ['NN rollout']
    """
    return tuple(_REGISTRY.values())


def predictor_kind(name: str) -> PredictorKind:
    """The registered kind called ``name``.

    Parameters
    ----------
    name : str
        A ``predictor.kind`` value.

    Returns
    -------
    PredictorKind

    Examples
    --------
    >>> predictor_kind("smith").label
    'classic Smith'
    """
    if name not in _REGISTRY:
        raise ValueError(f"predictor.kind = {name!r}: must be one of {registered_predictors()}")
    return _REGISTRY[name]


register_predictor(PredictorKind(
    "rollout", "NN rollout", _rollout, covered=True, baseline=True))
register_predictor(PredictorKind(
    "rollout_innovation", "NN rollout + innovation", _rollout_innovation, baseline=True,
    reason="the held innovation L y~ over the horizon is not in Lemma 2 (empirical only)"))
register_predictor(PredictorKind(
    "smith", "classic Smith", _smith_predict, baseline=True,
    reason="the classic additive Smith predictor is not analysed (empirical only)",
    state_fields=_smith_fields, update=_smith_update, initial=_smith_initial))
register_predictor(PredictorKind(
    "none", "no compensation", lambda step: step.xi_hat, baseline=True,
    reason="no delay compensation: Theorem 2 needs the rollout prediction"))
register_predictor(PredictorKind(
    "true_model", "true model", _rollout, baseline=True, oracle=True,
    reason="the oracle baseline uses the unknown f, g: it is a comparison, not a controller the theorems cover"))
