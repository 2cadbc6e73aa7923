"""An output directory that ncskit owns: it never overwrites files that another program wrote.

ncskit records every file it writes in ``.ncskit-manifest`` inside the directory. A file that
exists and is not in the manifest belongs to someone else: writing it raises ``FileExistsError``
unless ``overwrite=True``.
"""
from __future__ import annotations

import json
from pathlib import Path

__all__ = ["OutputDir"]

MANIFEST = ".ncskit-manifest"


class OutputDir:
    def __init__(self, path, overwrite: bool = False):
        self.path = Path(path)
        self.overwrite = overwrite
        if self.path.exists() and not self.path.is_dir():
            raise FileExistsError(f"output directory {str(self.path)!r} exists and is not a directory")
        self.path.mkdir(parents=True, exist_ok=True)
        self._manifest_path = self.path / MANIFEST
        self._owned = set(json.loads(self._manifest_path.read_text())) if self._manifest_path.exists() else set()

    def claim(self, name: str) -> Path:
        """Path for ``name``, refusing one that exists and that ncskit did not write."""
        target = self.path / name
        if target.exists() and name not in self._owned and not self.overwrite:
            raise FileExistsError(
                f"{str(target)!r} exists and was not written by ncskit; refusing to overwrite it (use --force)"
            )
        self._owned.add(name)
        self._manifest_path.write_text(json.dumps(sorted(self._owned), indent=1))
        return target
