"""ncskit: NN-observer-based networked control (Hua, Yu & Guan 2014, rebuilt): design, verify, simulate, export.

The layers are the packages ``ncskit.design``, ``ncskit.verification``, ``ncskit.simulation`` and
``ncskit.export``; this package holds the command line (``ncskit.cli``). ``__version__`` is the installed
distribution's version, defined once in pyproject.toml.
"""
from importlib import metadata

__all__ = ["__version__"]

__version__ = metadata.version("ncskit")
