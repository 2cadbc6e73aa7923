"""Where a run's arrays live: in memory, or in files on disk for a run too long to hold.

``simulate(..., store=DiskStore(folder))`` writes each saved field of the run (x, xi_hat, x_p, u, ...)
into an ``.npy`` file of a private scratch directory and gives them back as read-only memory maps, so a
long run needs memory only for the loop's current chunk of samples (``design.budget.STREAM_CHUNK``) and a
few numbers per sample. The scratch directory is created with mode 0700 inside the folder the user named
(never in a shared temporary path), its files are ncskit's own, and ``close`` removes it.
"""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["MemoryStore", "DiskStore", "MEMORY"]


class MemoryStore:
    """Arrays in memory (``numpy.empty``): what a run of ordinary length uses.

    Examples
    --------
    >>> MEMORY.empty("x", (3, 2)).shape
    (3, 2)
    """

    streamed = False

    def empty(self, name: str, shape: tuple) -> np.ndarray:
        """A new float array of ``shape``.

        Parameters
        ----------
        name : str
            The field's name (unused in memory).
        shape : tuple of int

        Returns
        -------
        numpy.ndarray
        """
        return np.empty(shape)

    def done(self, array: np.ndarray) -> np.ndarray:
        """``array`` once it is filled (unchanged in memory).

        Parameters
        ----------
        array : numpy.ndarray

        Returns
        -------
        numpy.ndarray
        """
        return array


MEMORY = MemoryStore()
"""The store of every run that is not streamed."""


class DiskStore:
    """Arrays in ``.npy`` files of a private scratch directory inside ``parent``.

    Parameters
    ----------
    parent : str or Path
        An existing directory (the command line passes its output folder).

    Examples
    --------
    >>> import tempfile
    >>> with DiskStore(tempfile.mkdtemp()) as store:
    ...     a = store.empty("run/x", (4, 2))
    ...     a[:] = 1.0
    ...     float(store.done(a).sum()), store.directory.exists()
    (8.0, True)
    >>> store.directory.exists()
    False
    """

    streamed = True

    def __init__(self, parent):
        parent = Path(parent)
        if not parent.is_dir():
            raise ValueError(f"stream directory {parent}: not an existing directory")
        # mkdtemp creates it with mode 0700 under a fresh unpredictable name
        self.directory = Path(tempfile.mkdtemp(prefix=".ncskit-stream-", dir=parent))
        self._count = 0

    def empty(self, name: str, shape: tuple) -> np.ndarray:
        """A new float array of ``shape`` backed by a file of the scratch directory.

        Parameters
        ----------
        name : str
            The field's name (part of the file name, for whoever looks into the directory).
        shape : tuple of int

        Returns
        -------
        numpy.memmap
            Writable until ``done``.
        """
        if not self.directory.is_dir():
            raise ValueError(f"stream directory {self.directory}: closed")
        self._count += 1
        safe = "".join(c if c.isalnum() else "_" for c in name)[:40]
        path = self.directory / f"{self._count:04d}_{safe}.npy"
        return np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=tuple(int(s) for s in shape))

    def done(self, array: np.ndarray) -> np.ndarray:
        """``array`` flushed to its file and mapped again read-only.

        Parameters
        ----------
        array : numpy.memmap
            An array of this store.

        Returns
        -------
        numpy.memmap
        """
        array.flush()
        return np.load(array.filename, mmap_mode="r")

    def close(self) -> None:
        """Remove the scratch directory and its files (the arrays mapped from them must not be used after)."""
        shutil.rmtree(self.directory, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
