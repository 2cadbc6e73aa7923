"""The controller's initial state as C data: the design's values and where an estimate xi_hat(0) goes.

The C wrapper has two resets: ``ncs_init`` (the design's ``initial_controller_state(design)``) and
``ncs_init_estimate(xhat0)`` (``initial_controller_state(design, xhat0)``). Rather than writing the
second one again in C for each predictor kind (xi_hat, a Smith predictor's stored model states, ...),
the export reads off from Python which state entries are copies of which entries of ``xhat0`` and
writes that as a table. Every other entry is a constant. So a new predictor kind whose initial
state copies the estimate needs no change in C.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ncskit.design import initial_controller_state
from ncskit.design.closed_loop import estimate_copies

__all__ = ["InitialStateData", "initial_state_data"]



@dataclass(frozen=True)
class InitialStateData:
    """The initial controller state and its dependence on the initial estimate.

    Parameters
    ----------
    values : numpy.ndarray
        ``initial_controller_state(design)`` (what ``ncs_init`` loads).
    estimate_copies : tuple of (int, int, int)
        Runs ``(offset, source, length)``: with an estimate ``xhat0`` of n entries,
        ``state[offset + i] = xhat0[(source + i) % n]`` for ``i < length`` (a run may repeat the
        estimate, as a buffer of stored model states does); all other entries keep ``values``.

    Examples
    --------
    >>> import numpy as np
    >>> data = InitialStateData(np.array([0.5, 0.0, 0.5, 0.0, 0.5, 0.0]), ((0, 0, 2), (2, 0, 4)))
    >>> data.with_estimate([2.0, 3.0]).tolist()
    [2.0, 3.0, 2.0, 3.0, 2.0, 3.0]
    """

    values: np.ndarray
    estimate_copies: tuple

    def with_estimate(self, xhat0) -> np.ndarray:
        """The initial state for another estimate, as ``ncs_init_estimate`` computes it.

        Parameters
        ----------
        xhat0 : array_like
            Initial observer estimate (n entries).

        Returns
        -------
        numpy.ndarray
            A copy of ``values`` with the estimate's entries placed.

        Examples
        --------
        >>> InitialStateData(np.zeros(3), ((1, 1, 2),)).with_estimate([3.0, 4.0]).tolist()
        [0.0, 4.0, 3.0]
        """
        xhat0 = np.ravel(np.asarray(xhat0, dtype=float))
        state = np.array(self.values, dtype=float)
        for offset, source, length in self.estimate_copies:
            state[offset:offset + length] = xhat0[(source + np.arange(length)) % xhat0.size]
        return state


def initial_state_data(design, networked: bool = False) -> InitialStateData:
    """Read the initial controller state of ``design`` as constants plus copies of the estimate.

    Parameters
    ----------
    design : Design
    networked : bool
        The time-stamped controller's state (``exported_networked``).

    Returns
    -------
    InitialStateData
        ``with_estimate(xhat0)`` equals ``initial_controller_state(design, xhat0)`` bit for bit.

    Raises
    ------
    ValueError
        When an entry of the initial state depends on the estimate other than as a copy of one entry
        (the C table cannot express it).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> initial_state_data(pendulum_design()).estimate_copies
    ((0, 0, 2),)
    """
    base = np.asarray(initial_controller_state(design, networked=True) if networked else
                      initial_controller_state(design), dtype=float)
    try:
        index = estimate_copies(design, networked)
    except ValueError as exc:
        raise ValueError(f"export-c: {exc}; ncs_init_estimate cannot reproduce it") from None
    n = design.n
    copies: list[list[int]] = []  # runs (offset, source, length) of consecutive copies
    for j in np.flatnonzero(index >= 0):
        i = int(index[j])
        if copies and copies[-1][0] + copies[-1][2] == j and (copies[-1][1] + copies[-1][2]) % n == i:
            copies[-1][2] += 1
        else:
            copies.append([int(j), i, 1])
    return InitialStateData(base, tuple(tuple(c) for c in copies))
