"""ncskit: NN-observer-based networked control (Hua, Yu & Guan 2014, rebuilt): design, verify, simulate, export."""
__version__ = "0.1.0"
