"""The Dask client of a command's ``--scheduler ADDRESS`` (``simulate --mc``, ``synthesize``)."""
from __future__ import annotations


def connect(address: str):
    """A Dask client connected to the scheduler at ``address`` (one-line errors when it cannot be).

    Parameters
    ----------
    address : str
        E.g. ``tcp://host:8786``.

    Returns
    -------
    distributed.Client

    Examples
    --------
    >>> connect("tcp://127.0.0.1:1")  # doctest: +SKIP
    Traceback (most recent call last):
    ...
    ValueError: --scheduler tcp://127.0.0.1:1: cannot connect to a Dask scheduler there (...)
    """
    try:
        from distributed import Client
    except ImportError:
        raise ValueError(f"--scheduler {address}: needs Dask's distributed (pip install 'ncskit[dask]')") from None
    try:
        return Client(address, timeout="5s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise ValueError(f"--scheduler {address}: cannot connect to a Dask scheduler there ({exc})") from None
