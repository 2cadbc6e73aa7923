"""An output directory that ncskit owns: it never overwrites, follows or creates files that another program owns.

ncskit records every file it writes in ``.ncskit-manifest`` inside the directory. A file that
exists and is not in the manifest belongs to someone else: writing it raises ``FileExistsError``
unless ``overwrite=True``. A name enters the manifest only after its file was written completely
(to a temporary file in the directory, then renamed into place), and the manifest itself is
replaced atomically, so a refused or failed command never claims a name. A name that is a
symbolic link (dangling or not), that is not a regular file, or that would leave the directory
(``..``, ``/``) is refused even with ``overwrite``: ncskit writes only inside the directory it was
given. An unreadable manifest counts as empty (ncskit then owns nothing there).
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Callable

__all__ = ["OutputDir", "MANIFEST"]

MANIFEST = ".ncskit-manifest"
"""Name of the file listing what ncskit wrote in a directory."""


def _read_manifest(path: Path) -> set:
    try:
        if path.is_symlink() or not path.is_file():
            return set()
        names = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):
        return set()
    if not isinstance(names, list):
        return set()
    return {n for n in names if isinstance(n, str) and n and "/" not in n and n not in (".", "..", MANIFEST)}


class OutputDir:
    """A directory in which ncskit writes only its own files.

    Parameters
    ----------
    path : str or Path
        The directory (created with its parents).
    overwrite : bool
        Also overwrite regular files that ncskit did not write (``--force``).

    Raises
    ------
    FileExistsError
        When ``path`` exists and is not a directory.

    Examples
    --------
    >>> import tempfile
    >>> out = OutputDir(tempfile.mkdtemp())
    >>> out.write_text("report.txt", "hello").name
    'report.txt'
    >>> out.owned
    ['report.txt']
    """

    def __init__(self, path, overwrite: bool = False):
        self.path = Path(path)
        self.overwrite = overwrite
        if self.path.exists() and not self.path.is_dir():
            raise FileExistsError(f"output directory {str(self.path)!r} exists and is not a directory")
        if self.path.is_symlink() and not self.path.exists():
            raise FileExistsError(f"output directory {str(self.path)!r} is a dangling symbolic link")
        self.path.mkdir(parents=True, exist_ok=True)
        self._manifest_path = self.path / MANIFEST
        self._owned = _read_manifest(self._manifest_path)

    @property
    def owned(self) -> list:
        """The names ncskit has written here, sorted."""
        return sorted(self._owned)

    def claim(self, name: str) -> Path:
        """Path for ``name`` if ncskit may write it; nothing is written and nothing recorded.

        Parameters
        ----------
        name : str
            File name inside the directory (no directory part).

        Returns
        -------
        Path

        Raises
        ------
        FileExistsError
            When the file exists, is not in the manifest and ``overwrite`` is not set; when it is a
            symbolic link or not a regular file.
        ValueError
            When ``name`` is not a plain file name.

        Examples
        --------
        >>> import tempfile
        >>> OutputDir(tempfile.mkdtemp()).claim("a.csv").suffix
        '.csv'
        """
        if not isinstance(name, str) or not name or "/" in name or "\0" in name or name in (".", "..", MANIFEST):
            raise ValueError(f"output file name {name!r}: must be a plain file name inside {str(self.path)!r}")
        target = self.path / name
        if target.is_symlink():
            raise FileExistsError(f"{str(target)!r} is a symbolic link; refusing to write through it (remove it)")
        if target.exists() and not target.is_file():
            raise FileExistsError(f"{str(target)!r} exists and is not a regular file; refusing to replace it")
        if target.exists() and name not in self._owned and not self.overwrite:
            raise FileExistsError(
                f"{str(target)!r} exists and was not written by ncskit; refusing to overwrite it (use --force)"
            )
        return target

    def write_with(self, name: str, writer: Callable[[Path], object]) -> Path:
        """Write ``name`` by calling ``writer(temporary path)``, rename it into place, then record it.

        Parameters
        ----------
        name : str
            File name inside the directory.
        writer : callable
            Writes the whole file at the path it is given (which ends with the same suffix as ``name``).

        Returns
        -------
        Path
            The written file.

        Examples
        --------
        >>> import tempfile
        >>> out = OutputDir(tempfile.mkdtemp())
        >>> out.write_with("b.txt", lambda p: p.write_text("b")).read_text()
        'b'
        """
        target = self.claim(name)
        fd, partial = tempfile.mkstemp(prefix=f".{name}.", suffix=f".part{target.suffix}", dir=self.path)
        os.close(fd)
        partial = Path(partial)
        try:
            writer(partial)
            self.claim(name)  # still ours: nothing replaced it by a link meanwhile
            os.replace(partial, target)
        except BaseException:
            partial.unlink(missing_ok=True)
            raise
        self.record(name)
        return target

    def write_text(self, name: str, text: str) -> Path:
        """Write ``text`` (UTF-8) as ``name``; see ``write_with``.

        Parameters
        ----------
        name : str
        text : str

        Returns
        -------
        Path
        """
        return self.write_with(name, lambda p: p.write_text(text, encoding="utf-8"))

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Write ``data`` as ``name``; see ``write_with``.

        Parameters
        ----------
        name : str
        data : bytes

        Returns
        -------
        Path
        """
        return self.write_with(name, lambda p: p.write_bytes(data))

    def record(self, name: str) -> None:
        """Enter ``name`` (a file just written completely) into the manifest, replacing it atomically.

        Parameters
        ----------
        name : str
        """
        target = self.path / name
        if "/" in name or name in (".", "..", MANIFEST) or target.is_symlink() or not target.is_file():
            raise ValueError(f"{str(target)!r}: not a regular file ncskit wrote; not recorded")
        self._owned.add(name)
        fd, partial = tempfile.mkstemp(prefix=f"{MANIFEST}.", suffix=".part", dir=self.path)
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(json.dumps(sorted(self._owned), indent=1))
            if self._manifest_path.is_symlink():
                raise FileExistsError(f"{str(self._manifest_path)!r} is a symbolic link; refusing to write through it")
            os.replace(partial, self._manifest_path)
        except BaseException:
            Path(partial).unlink(missing_ok=True)
            raise
