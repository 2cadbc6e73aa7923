"""The command line's name for ``ncskit.export.output_dir`` (the commands import ``OutputDir`` from here)."""
from ncskit.export.output_dir import OutputDir

__all__ = ["OutputDir"]
