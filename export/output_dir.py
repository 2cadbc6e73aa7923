"""An output directory that ncskit owns: it never overwrites files that another program wrote.

ncskit records every file it writes in ``.ncskit-manifest`` inside the directory. A file that
exists and is not in the manifest belongs to someone else: writing it raises ``FileExistsError``
unless ``overwrite=True``.
"""
from __future__ import annotations

import json
from pathlib import Path

__all__ = ["OutputDir", "MANIFEST"]

MANIFEST = ".ncskit-manifest"
"""Name of the file listing what ncskit wrote in a directory."""


class OutputDir:
    """A directory in which ncskit writes only its own files.

    Parameters
    ----------
    path : str or Path
        The directory (created with its parents).
    overwrite : bool
        Also overwrite files that ncskit did not write (``--force``).

    Raises
    ------
    FileExistsError
        When ``path`` exists and is not a directory.

    Examples
    --------
    >>> import tempfile
    >>> out = OutputDir(tempfile.mkdtemp())
    >>> out.claim("report.txt").name
    'report.txt'
    """

    def __init__(self, path, overwrite: bool = False):
        self.path = Path(path)
        self.overwrite = overwrite
        if self.path.exists() and not self.path.is_dir():
            raise FileExistsError(f"output directory {str(self.path)!r} exists and is not a directory")
        self.path.mkdir(parents=True, exist_ok=True)
        self._manifest_path = self.path / MANIFEST
        self._owned = set(json.loads(self._manifest_path.read_text())) if self._manifest_path.exists() else set()

    def claim(self, name: str) -> Path:
        """Path for ``name``, refusing one that exists and that ncskit did not write.

        Parameters
        ----------
        name : str
            File name inside the directory; recorded in the manifest.

        Returns
        -------
        Path

        Raises
        ------
        FileExistsError
            When the file exists, is not in the manifest and ``overwrite`` is not set.

        Examples
        --------
        >>> import tempfile
        >>> OutputDir(tempfile.mkdtemp()).claim("a.csv").suffix
        '.csv'
        """
        target = self.path / name
        if target.exists() and name not in self._owned and not self.overwrite:
            raise FileExistsError(
                f"{str(target)!r} exists and was not written by ncskit; refusing to overwrite it (use --force)"
            )
        self._owned.add(name)
        self._manifest_path.write_text(json.dumps(sorted(self._owned), indent=1))
        return target
