"""Reading a user's input file (a design, a certificate): every way it can fail is one ``ValueError`` line.

A missing file, a directory, a FIFO or device, a symlink loop, a file without read permission, an
unreadable special file such as ``/proc/self/mem``, a file larger than ``MAX_INPUT_BYTES`` and text
that is not UTF-8 are each reported with the file's name and the reason, never as a traceback or a
hang (a FIFO is refused before it is opened, so reading never blocks).
"""
from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

__all__ = ["read_input_text", "MAX_INPUT_BYTES"]

MAX_INPUT_BYTES = 16 * 2**20
"""Largest design or certificate file read (16 MiB; the shipped ones are a few kB)."""

_REASONS = {
    errno.ENOENT: "no such file",
    errno.ENOTDIR: "no such file (a part of the path is not a directory)",
    errno.ELOOP: "a symlink loop",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EISDIR: "is a directory",
    errno.ENAMETOOLONG: "file name too long",
}


def _reason(exc: OSError) -> str:
    return _REASONS.get(exc.errno, f"cannot be read ({exc.strerror or type(exc).__name__})")


def read_input_text(path, what: str = "file", max_bytes: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of the regular file ``path``, or ``ValueError`` naming it and the reason.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What to call it in messages ("design file", "certificate file").
    max_bytes : int
        Refuse a larger file.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        When the file is missing, not a regular file, unreadable, too large or not UTF-8.

    Examples
    --------
    >>> import tempfile
    >>> read_input_text(tempfile.mkdtemp(), "design file")
    Traceback (most recent call last):
    ...
    ValueError: design file '...': is a directory
    """
    name = f"{what} {str(path)!r}"
    try:
        st = os.stat(path)
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the name
        raise ValueError(f"{name}: {_reason(exc) if isinstance(exc, OSError) else 'not a valid file name'}") \
            from None
    if stat.S_ISDIR(st.st_mode):
        raise ValueError(f"{name}: is a directory")
    if not stat.S_ISREG(st.st_mode):
        kind = "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device or special file"
        raise ValueError(f"{name}: is {kind}, not a regular file")
    if st.st_size > max_bytes:
        raise ValueError(f"{name}: {st.st_size} bytes, larger than the {max_bytes} bytes an input file may have")
    try:
        with open(Path(path), "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise ValueError(f"{name}: {_reason(exc)}") from None
    if len(data) > max_bytes:
        raise ValueError(f"{name}: larger than the {max_bytes} bytes an input file may have")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise ValueError(f"{name}: not UTF-8 text (byte 0x{data[exc.start]:02x} on line {line})") from None
