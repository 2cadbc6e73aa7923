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

from ncskit.design import controller_layout, initial_controller_state

__all__ = ["InitialStateData", "initial_state_data"]

# Two estimates with distinct entries, neither equal to the other anywhere: an entry that equals the
# probe's i-th entry under both is a copy of xhat0[i]; one that equals itself under both is a constant.
_PROBES = (0.3173, -1.7191)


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


def initial_state_data(design) -> InitialStateData:
    """Read the initial controller state of ``design`` as constants plus copies of the estimate.

    Parameters
    ----------
    design : Design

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
    n = design.n
    base = np.asarray(initial_controller_state(design), dtype=float)
    probes = [np.arange(n) + _PROBES[0], -(np.arange(n) + 1.0) + _PROBES[1]]
    states = [np.asarray(initial_controller_state(design, p), dtype=float) for p in probes]
    names = controller_layout(design)
    copies: list[list[int]] = []
    for j in range(base.size):
        if states[0][j] == states[1][j]:
            continue
        hits = [i for i in range(n) if states[0][j] == probes[0][i] and states[1][j] == probes[1][i]]
        if len(hits) != 1:
            field = next(name for name in names.names if j < names.slice(name).stop)
            raise ValueError(f"export-c: initial state entry {j} (field {field!r}) depends on xhat0 other than as a "
                             "copy of one entry; ncs_init_estimate cannot reproduce it")
        i = hits[0]
        if copies and copies[-1][0] + copies[-1][2] == j and (copies[-1][1] + copies[-1][2]) % n == i:
            copies[-1][2] += 1
        else:
            copies.append([j, i, 1])
    data = InitialStateData(base, tuple(tuple(c) for c in copies))
    if not np.array_equal(data.with_estimate(design.xhat0), base):
        raise ValueError("export-c: initial_controller_state is not constant-or-copy in xhat0; "
                         "ncs_init_estimate cannot reproduce it")
    return data
