"""The loop rollout as compiled C: CasADi code generation, gcc, and an on-disk cache.

``compiled_rollout(design)`` generates C for the design's ``loop_step`` with CasADi
(``ncskit.design.codegen.generate_c``, the code generator the C export uses too), appends a
serial driver over K samples (``simulation/c/loop_driver.c``, CasADi's external-function API,
the C size does not grow with K), compiles it with gcc into a shared library and loads it with
``casadi.external``. It computes what ``loop_step.mapaccum(K)`` computes (``rollout_function``,
still used by the VM backend) without mapaccum's per-level state copies. The library is cached under

    $NCSKIT_CACHE or ~/.cache/ncskit, in compiled/<design hash[:16]>-<name>-<source hash[:12]>.so

so a second process with the same design (and the same CasADi-generated source) loads it
without compiling, but only once it has checked the library against the record ``<stem>.sha256``
written when it was compiled (the source's hash and the library's own SHA-256): a truncated, replaced
or planted file is never loaded but rebuilt, with a one-line ``CacheWarning``. The directory is the
user's own with mode 0700; one that is not (another owner, open to others, read-only, not a
directory) is reported once and a private temporary directory of the process is used instead. The
generated C is written next to it. Compilation goes to a temporary file
first and is renamed into place, so concurrent processes never load a half-written library.
Each load refreshes the library's modification time; compiling a new library removes the ones
unused for ``CACHE_MAX_AGE_DAYS`` (``prune_cache``).

The compiled loop evaluates exactly the same SX graph as ``design.loop_rollout``; only the
evaluator differs (machine code instead of CasADi's virtual machine), so results agree to
floating-point rounding (no fast-math flags are used).
"""
from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import re
import shutil
import subprocess
import tempfile
import time
import warnings
from collections import OrderedDict
from pathlib import Path

import casadi as ca
import numpy as np

from ncskit.design.closed_loop import loop_step
from ncskit.design.codegen import fill_placeholders, generate_c

__all__ = ["compiled_rollout", "CompiledRollout", "CompiledLoop", "compiled_loop", "cache_dir", "compile_function",
           "loop_function", "rollout_function", "prune_cache", "CFLAGS", "OPTIONAL_CFLAGS", "CACHE_MAX_AGE_DAYS",
           "LOADED_LIBRARIES_MAX", "COMPILED_LOOPS_MAX", "BatchedLoop",
           "lane_step_source", "BATCH_LANES", "LANE_TARGETS"]

CFLAGS = ("-O3", "-fno-math-errno", "-fno-trapping-math", "-ffp-contract=off", "-fPIC", "-shared")
"""IEEE-preserving optimisation flags (no -ffast-math: NaN/inf of diverging runs stay visible; no FMA
contraction, so the library computes bit for bit what CasADi's virtual machine computes)."""

OPTIONAL_CFLAGS = ("-fno-semantic-interposition",)
"""Used when the compiler accepts them: lets gcc call the loop step directly inside the library
(measured 1.47 -> 1.30 us per sample of the pendulum loop)."""

_ACCEPTED: dict[str, tuple[str, ...]] = {}


def _cflags() -> tuple[str, ...]:
    cc = _compiler()
    if cc not in _ACCEPTED:
        ok = []
        with tempfile.TemporaryDirectory(prefix="ncskit-cc-") as tmp:
            src = Path(tmp) / "probe.c"
            src.write_text("int ncs_probe(void) { return 0; }\n")
            for flag in OPTIONAL_CFLAGS:
                proc = subprocess.run([cc, flag, "-fPIC", "-shared", str(src), "-o", str(Path(tmp) / "probe.so")],
                                      capture_output=True, text=True)
                if proc.returncode == 0 and not proc.stderr.strip():
                    ok.append(flag)
        _ACCEPTED[cc] = CFLAGS + tuple(ok)
    return _ACCEPTED[cc]

LOADED_LIBRARIES_MAX = 64
"""Loaded libraries (``casadi.external``) kept per process, least recently used dropped first."""

COMPILED_LOOPS_MAX = 16
"""``CompiledLoop`` objects kept per process by ``compiled_loop`` (one per design hash), LRU."""


def cache_dir() -> Path:
    """Root of the compiled-library cache.

    Returns
    -------
    Path
        ``$NCSKIT_CACHE`` when set (read at each call, so a test or a process can redirect it), else
        ``~/.cache/ncskit``.

    Examples
    --------
    >>> import os
    >>> from unittest import mock
    >>> with mock.patch.dict(os.environ, {"NCSKIT_CACHE": "/tmp/ncskit-cache-example"}):
    ...     print(cache_dir())
    /tmp/ncskit-cache-example
    """
    root = os.environ.get("NCSKIT_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "ncskit"


def _compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        raise ValueError("compiled backend: no C compiler found (install gcc or set CC); use backend='vm'")
    return cc


def _generate(fun: ca.Function) -> bytes:
    """CasADi's C for ``fun`` (no header), as bytes."""
    return generate_c(fun)[f"{fun.name()}.c"].encode()


class CacheWarning(UserWarning):
    """A one-line notice about the compiled-library cache (a corrupt entry rebuilt, an unusable directory).

    Examples
    --------
    >>> issubclass(CacheWarning, UserWarning)
    True
    """


_NOTICED: set[str] = set()
_PRIVATE: list[Path] = []


def _notice(key: str, message: str):
    """Warn once per process and ``key`` (one line: no source line is shown)."""
    if key not in _NOTICED:
        _NOTICED.add(key)
        warnings.warn_explicit(message, CacheWarning, "ncskit cache", 0)


def _private_directory() -> Path:
    """A fresh 0700 directory of this process (never a fixed, shared path)."""
    if not _PRIVATE:
        _PRIVATE.append(Path(tempfile.mkdtemp(prefix="ncskit-cache-")))  # mkdtemp: mode 0700, owned by us
    return _PRIVATE[0]


def _usable(directory: Path) -> str:
    """Why ``directory`` cannot hold trusted libraries ('' when it can): ours, not writable by others, writable."""
    try:
        directory.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = os.lstat(directory)
    except OSError as exc:
        return f"cannot be created ({exc.strerror or exc})"
    if os.path.islink(directory) or not os.path.isdir(directory):
        return "is not a directory (or is a symbolic link)"
    if st.st_uid != os.getuid():
        return "belongs to another user"
    if st.st_mode & 0o077:
        try:
            os.chmod(directory, 0o700)
        except OSError:
            return "is open to other users and cannot be made private"
    if not os.access(directory, os.W_OK | os.X_OK):
        return "is read-only"
    return ""


def _cache_directory(directory: Path | None) -> Path:
    directory = Path(directory) if directory is not None else cache_dir() / "compiled"
    problem = _usable(directory)
    if problem:
        private = _private_directory()
        _notice(str(directory), f"compiled-library cache {str(directory)!r} {problem}; compiling into the private "
                                f"temporary directory {str(private)!r} for this process")
        return private
    return directory


def _library_digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _verified(lib: Path, src_hash: str) -> bool:
    """Whether ``lib`` is the library compiled from the source of hash ``src_hash``: its record names that
    source and the file's own SHA-256 matches the record. Nothing is loaded by its name alone."""
    record = lib.with_suffix(".sha256")
    try:
        if lib.is_symlink() or record.is_symlink() or not lib.is_file():
            return False
        source_digest, library_digest = record.read_text().split()
        return source_digest == src_hash and library_digest == _library_digest(lib)
    except (OSError, ValueError):
        return False


def _build(name: str, source: bytes, key: str, directory: Path | None = None) -> Path:
    """Compile ``source`` into the cache (once) and return the library's path."""
    directory = _cache_directory(directory)
    try:
        return _build_in(name, source, key, directory)
    except OSError as exc:  # a cache that cannot be written after all (a read-only file system, a full disk)
        if directory in _PRIVATE:
            raise
        private = _private_directory()
        _notice(str(directory), f"compiled-library cache {str(directory)!r} cannot be written "
                                f"({exc.strerror or exc}); compiling into the private temporary directory "
                                f"{str(private)!r} for this process")
        return _build_in(name, source, key, private)


def _build_in(name: str, source: bytes, key: str, directory: Path) -> Path:
    flags = _cflags()
    src_hash = hashlib.sha256(source + " ".join(flags).encode() + ca.__version__.encode()).hexdigest()
    stem = f"{key[:16]}-{name}-{src_hash[:12]}"
    lib = directory / f"{stem}.so"
    c_path = directory / f"{stem}.c"
    if _verified(lib, src_hash):
        _touch(lib)
        _touch(c_path)
        return lib
    if lib.exists() or lib.is_symlink():
        _notice(str(lib), f"cached library {str(lib)!r} does not match its source digest (corrupt, truncated or "
                          "not written by ncskit); rebuilt")
    _write_atomically(c_path, source)
    fd, partial = tempfile.mkstemp(prefix=f"{stem}.so", suffix=".part", dir=directory)
    os.close(fd)
    cmd = [_compiler(), *flags, str(c_path), "-o", partial, "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        Path(partial).unlink(missing_ok=True)
        raise ValueError(f"compiled backend: {' '.join(cmd)} failed: {proc.stderr.strip()[:500]}")
    _write_atomically(lib.with_suffix(".sha256"), f"{src_hash} {_library_digest(Path(partial))}\n".encode())
    os.replace(partial, lib)
    prune_cache(directory=directory, keep=(lib, c_path, lib.with_suffix(".sha256")))
    return lib


def _touch(path: Path):
    """Mark a cached library as used (its modification time is the cache's last-use clock)."""
    try:
        os.utime(path)
    except OSError:
        pass


def _write_atomically(path: Path, data: bytes):
    fd, partial = tempfile.mkstemp(prefix=path.name, suffix=".part", dir=path.parent)
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
    os.replace(partial, path)


_CACHE_NAME = re.compile(r"^[^/]+-[A-Za-z0-9_]+-[0-9a-f]{12}\.(so|c|sha256)$")
_PARTIAL_NAME = re.compile(r"^[^/]+-[A-Za-z0-9_]+-[0-9a-f]{12}\.(so|c|sha256).*\.part$")

CACHE_MAX_AGE_DAYS = 30.0
"""Libraries (and their C) unused for this long are removed whenever a new one is compiled."""


def prune_cache(max_age_days: float = CACHE_MAX_AGE_DAYS, directory: Path | None = None, keep=()) -> list[Path]:
    """Remove compiled libraries and their C sources not used for ``max_age_days``.

    A library's modification time is refreshed each time it is loaded, so only libraries that no
    process has asked for in that time go (a process that has one loaded keeps its mapping).
    Leftover partial files of interrupted compiles older than a day go as well. Only file names
    this module writes are considered.

    Parameters
    ----------
    max_age_days : float
        Age (since last use) beyond which a library goes; finite and >= 0.
    directory : Path, optional
        Cache directory (default ``cache_dir() / "compiled"``).
    keep : iterable of Path
        Files never removed (the library just compiled).

    Returns
    -------
    list of Path
        The files removed.

    Raises
    ------
    ValueError
        When ``max_age_days`` is negative or not finite.

    Examples
    --------
    >>> import tempfile
    >>> prune_cache(directory=Path(tempfile.mkdtemp()))
    []
    """
    if not np.isfinite(max_age_days) or max_age_days < 0:
        raise ValueError(f"max_age_days = {max_age_days!r}: need a finite age >= 0")
    directory = _cache_directory(directory)
    now = time.time()
    keep = {Path(k).resolve() for k in keep}
    removed = []
    for path in directory.iterdir():
        if path.resolve() in keep or not path.is_file():
            continue
        # only names this module writes: <key>-<function>-<12 hex of the source hash>.so/.c (+ ".part")
        if _CACHE_NAME.match(path.name):
            limit = max_age_days * 86400.0
        elif _PARTIAL_NAME.match(path.name):
            limit = 86400.0
        else:
            continue
        try:
            if now - path.stat().st_mtime > limit:
                path.unlink()
                removed.append(path)
        except OSError:  # removed meanwhile by another process
            pass
    return removed


@functools.lru_cache(maxsize=LOADED_LIBRARIES_MAX)
def _external(name: str, lib: str) -> ca.Function:
    """``casadi.external`` of a cached library; the path names the full source (its hash), so it is the key."""
    return ca.external(name, lib)


def _load(name: str, source: bytes, key: str, directory: Path | None = None) -> ca.Function:
    """Compile ``source`` (C exporting the CasADi function ``name``) into the cache and load it."""
    return _external(name, str(_build(name, source, key, directory)))


def compile_function(fun: ca.Function, key: str, directory: Path | None = None) -> ca.Function:
    """Generate C for ``fun``, compile it (cached under ``key``) and load it as an external.

    Parameters
    ----------
    fun : casadi.Function
        The function to compile (``ncskit.design.codegen.generate_c``).
    key : str
        Cache key prefix (for instance the design hash); the source hash is appended.
    directory : Path, optional
        Cache directory (default ``cache_dir() / "compiled"``).

    Returns
    -------
    casadi.Function
        The compiled library loaded with ``casadi.external``; same inputs, outputs and values as ``fun``.

    Raises
    ------
    ValueError
        When no C compiler is found or compilation fails.

    Examples
    --------
    >>> import tempfile
    >>> x = ca.SX.sym("x")
    >>> f = compile_function(ca.Function("ncs_doc_twice", [x], [2 * x]), "doc", Path(tempfile.mkdtemp()))
    >>> float(f(1.5))
    3.0
    """
    return _load(fun.name(), _generate(fun), key, directory)


_DRIVER = Path(__file__).with_name("c") / "loop_driver.c"


def _loop_source(step: ca.Function, key: str, K: int, with_states: bool) -> tuple[str, bytes]:
    """(exported name, C source): ``step`` generated by CasADi plus the driver over K samples."""
    tag = hashlib.sha256(key.encode()).hexdigest()[:12]
    # a name of its own, so that two loaded libraries never share an exported step symbol
    step_name = f"ncs_step_{tag}"
    renamed = ca.Function(step_name, step.sx_in(), step.call(step.sx_in()))
    name = f"ncs_loop_{'s' if with_states else 'f'}{K}_{tag}"
    fields = {"NAME": name, "STEP": step_name, "S": step.size1_in(0), "NR": step.size1_in(1),
              "ND": step.size1_out(1), "K": K, "KS": K if with_states else 1, "ALL_STATES": int(bool(with_states))}
    driver = fill_placeholders(_DRIVER.read_text(), fields, "simulation/c/loop_driver.c")
    return name, _generate(renamed) + b"\n" + driver.encode()


def _check_step(step: ca.Function):
    if step.n_in() != 3 or step.n_out() != 2 or step.size2_in(0) != 1 or step.size1_out(0) != step.size1_in(0) \
            or step.size1_in(2) != 1:
        raise ValueError(f"{step.name()}: a loop step must map (state, ref, d) -> (state_next, diag) with a column "
                         f"state, scalar d and state_next the size of state")


def loop_function(design, K: int = 1000, with_states: bool = False, directory: Path | None = None,
                  step: ca.Function | None = None, key: str | None = None) -> ca.Function:
    """K samples of the loop as compiled C: CasADi's generated ``loop_step`` driven by a serial C loop.

    Same signature and values as ``rollout_function(design, K, with_states)`` (the mapaccum), which
    it replaces in the compiled backend: CasADi's mapaccum splits K into nested blocks of 10 and
    copies every state at each level, which cost as much as the loop step itself (bench/speed.py).
    The driver (``simulation/c/loop_driver.c``) exports CasADi's external-function API, so the
    result is an ordinary ``casadi.Function`` (``map(B, "thread", n)`` works on it).

    Parameters
    ----------
    design : Design
        The design whose loop is compiled (its hash keys the cache).
    K : int
        Samples per call.
    with_states : bool
        First output all K states (``size x K``) or only the last one (``size x 1``).
    directory : Path, optional
        Cache directory.
    step, key : casadi.Function and str, optional
        Another step ``(state, ref, d) -> (state_next, diag)`` to drive (default the design's
        ``loop_step``) and a cache key naming it.

    Returns
    -------
    casadi.Function
        ``(state0, R, D) -> (states, diags)`` with R of shape (n+1, K) and D of shape (1, K).

    Raises
    ------
    ValueError
        When ``K`` is not an integer >= 1, or a custom step has no key or the wrong signature.

    Examples
    --------
    >>> from ncskit.design import initial_loop_state, pendulum_design
    >>> design = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
    >>> f = loop_function(design, K=10)
    >>> states, diags = f(initial_loop_state(design), np.zeros((3, 10)), np.zeros((1, 10)))
    >>> states.shape, diags.shape[1]
    ((152, 1), 10)
    """
    if int(K) != K or K < 1:
        raise ValueError(f"K = {K!r}: need an integer >= 1 samples per call")
    step, key = _step_and_key(design, step, key)
    name, source = _loop_source(step, key, int(K), with_states)
    return _load(name, source, design.hash, directory)


def _step_and_key(design, step, key):
    if step is None:
        return loop_step(design), design.hash
    if key is None:
        raise ValueError("loop_function/CompiledLoop: a custom step needs a cache key")
    _check_step(step)
    return step, f"{design.hash}-{key}"


class CompiledLoop:
    """The compiled loop called through ctypes on numpy memory (no conversions).

    ``run(state0, R, D, with_states)`` runs ``R.shape[1]`` samples in one call of the driver's
    ``_run`` entry (any length; the library is the one ``loop_function`` loads).

    Parameters
    ----------
    design : Design
        The design whose loop is compiled.
    step, key : casadi.Function and str, optional
        As in ``loop_function``.
    directory : Path, optional
        Cache directory.

    Examples
    --------
    >>> from ncskit.design import initial_loop_state, pendulum_design
    >>> design = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
    >>> loop = CompiledLoop(design)
    >>> final, diags = loop.run(initial_loop_state(design), np.zeros((3, 5)), np.zeros(5))
    >>> final.shape, diags.shape[1]
    ((152, 1), 5)
    """

    def __init__(self, design, step: ca.Function | None = None, key: str | None = None,
                 directory: Path | None = None):
        step, key = _step_and_key(design, step, key)
        name, source = _loop_source(step, key, 1000, False)
        self.path = _build(name, source, design.hash, directory)
        lib = ctypes.CDLL(str(self.path))
        dp = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
        self._run = getattr(lib, f"{name}_run")
        self._run.restype = ctypes.c_int
        self._run.argtypes = [ctypes.c_longlong, ctypes.c_int, dp, dp, dp, dp, dp, ctypes.c_void_p, dp]
        work = getattr(lib, f"{name}_work")
        sizes = [ctypes.c_longlong(0) for _ in range(4)]
        if work(*[ctypes.byref(v) for v in sizes]):
            raise RuntimeError(f"{self.path}: work-size query failed")
        self._n_iw, self._n_w = sizes[2].value, sizes[3].value
        self.size, self.n_ref, self.n_diag = step.size1_in(0), step.size1_in(1), step.size1_out(1)

    def run(self, state0, R, D, with_states: bool = False):
        """Run the loop for ``N = R.shape[1]`` samples.

        Parameters
        ----------
        state0 : array_like
            Loop state (``size`` entries).
        R : array_like
            Reference rows (y_d, ..., y_d^(n)), shape (n+1, N).
        D : array_like
            Disturbance samples, N entries.
        with_states : bool
            Return every state (``size x N``) instead of only the final one (``size x 1``).

        Returns
        -------
        states : numpy.ndarray
            (size, N) or (size, 1).
        diags : numpy.ndarray
            (n_diag, N), one column per sample (``diag_layout``).

        Raises
        ------
        ValueError
            When the shapes do not fit the loop.

        Examples
        --------
        >>> from ncskit.design import initial_loop_state, pendulum_design
        >>> design = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
        >>> states, _ = compiled_loop(design).run(initial_loop_state(design), np.zeros((3, 4)), np.zeros(4), True)
        >>> states.shape
        (152, 4)
        """
        R = np.asarray(R, dtype=float)
        N = R.shape[1]
        state0 = np.ascontiguousarray(np.asarray(state0, dtype=float).ravel())
        D = np.ascontiguousarray(np.asarray(D, dtype=float).ravel())
        if state0.size != self.size or R.shape[0] != self.n_ref or D.size != N:
            raise ValueError(f"compiled loop: state0 has {state0.size} entries (need {self.size}), R is "
                             f"{R.shape} (need ({self.n_ref}, N)), D has {D.size} samples (need {N})")
        Rt = np.ascontiguousarray(R.T)  # column-major (n+1) x N, as CasADi stores it
        states = np.empty((N if with_states else 1, self.size))
        diags = np.empty((N, self.n_diag))
        w = np.empty(self._n_w)
        iw = (ctypes.c_longlong * max(self._n_iw, 1))()
        if self._run(N, int(bool(with_states)), state0, Rt, D, states, diags, ctypes.cast(iw, ctypes.c_void_p), w):
            raise RuntimeError(f"{self.path}: the compiled loop step failed")
        return states.T, diags.T


_LOOPS: OrderedDict[str, CompiledLoop] = OrderedDict()


def compiled_loop(design) -> CompiledLoop:
    """``CompiledLoop(design)``, kept per design hash in this process (the ``COMPILED_LOOPS_MAX`` most recent).

    Parameters
    ----------
    design : Design

    Returns
    -------
    CompiledLoop
        The same object for the same design hash while it stays among the most recently used.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> design = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
    >>> compiled_loop(design) is compiled_loop(design)
    True
    """
    loop = _LOOPS.pop(design.hash, None)
    if loop is None:
        loop = CompiledLoop(design)
    _LOOPS[design.hash] = loop  # most recent last
    while len(_LOOPS) > COMPILED_LOOPS_MAX:
        _LOOPS.popitem(last=False)
    return loop


class CompiledRollout:
    """Drop-in for ``design.LoopRollout`` evaluated by the compiled loop (``CompiledLoop``).

    ``(state0, R, D) -> (states, diags)``: R is (n+1, N), D is (1, N).

    Parameters
    ----------
    design : Design
        The design whose loop runs.
    steps : int
        Horizon N in samples.
    with_states : bool
        Return every loop state (``size x N``). With ``False`` only the final state is returned,
        as a single column.

    Raises
    ------
    ValueError
        When ``steps`` is not an integer >= 1.

    Examples
    --------
    >>> from ncskit.design import initial_loop_state, pendulum_design
    >>> design = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
    >>> rollout = CompiledRollout(design, 3)
    >>> rollout(initial_loop_state(design), np.zeros((3, 3)), np.zeros((1, 3)))[0].shape
    (152, 3)
    """

    def __init__(self, design, steps: int, with_states: bool = True):
        if int(steps) != steps or steps < 1:
            raise ValueError(f"steps = {steps!r}: need an integer >= 1")
        self.design = design
        self.steps = int(steps)
        self.with_states = bool(with_states)
        self.loop = compiled_loop(design)

    def __call__(self, state0, R, D):
        """Run the rollout from ``state0``.

        Parameters
        ----------
        state0 : array_like
            Loop state.
        R : array_like
            Reference rows, shape (n+1, steps).
        D : array_like
            Disturbance samples, shape (1, steps).

        Returns
        -------
        tuple of numpy.ndarray
            ``(states, diags)`` as ``CompiledLoop.run`` returns them.

        Raises
        ------
        ValueError
            When R or D do not have ``steps`` columns.

        Examples
        --------
        >>> from ncskit.design import initial_loop_state, pendulum_design
        >>> design = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
        >>> _, diags = compiled_rollout(design, 2)(initial_loop_state(design), np.zeros((3, 2)), np.zeros((1, 2)))
        >>> diags.shape[1]
        2
        """
        R = np.atleast_2d(np.asarray(R, dtype=float))
        D = np.atleast_2d(np.asarray(D, dtype=float))
        if R.shape[1] != self.steps or D.shape[1] != self.steps:
            raise ValueError(f"reference/disturbance have {R.shape[1]}/{D.shape[1]} columns; "
                             f"rollout has {self.steps} steps")
        return self.loop.run(state0, R, D, self.with_states)


def rollout_function(design, K: int, with_states: bool = True) -> ca.Function:
    """``(state0, R, D) -> (states or final state, diags)`` over K samples: loop_step's mapaccum.

    Parameters
    ----------
    design : Design
        The design whose ``loop_step`` is accumulated.
    K : int
        Samples per call.
    with_states : bool
        First output all K states (``size x K``) or only the last one (``size x 1``).

    Returns
    -------
    casadi.Function
        An MX Function evaluated by CasADi's virtual machine (the VM backend of the Monte Carlo).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> rollout_function(pendulum_design(), 4, with_states=False).name()
    'ncs_rollout_f4'
    """
    step = loop_step(design)
    acc = step.mapaccum("ncs_acc", K)
    s0 = ca.MX.sym("state0", step.size1_in(0))
    R = ca.MX.sym("R", step.size1_in(1), K)
    D = ca.MX.sym("D", 1, K)
    X, G = acc(s0, R, D)
    first = X if with_states else X[:, -1]
    name = f"ncs_rollout_{'s' if with_states else 'f'}{K}"
    return ca.Function(name, [s0, R, D], [first, G], ["state0", "R", "D"], ["states", "diags"])


def compiled_rollout(design, steps: int, with_states: bool = True) -> CompiledRollout:
    """The loop over ``steps`` samples through compiled C.

    Parameters
    ----------
    design : Design
        The design whose loop runs.
    steps : int
        Horizon N in samples.
    with_states : bool
        Return every loop state, or only the final one.

    Returns
    -------
    CompiledRollout

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> compiled_rollout(pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1}), 10).steps
    10
    """
    return CompiledRollout(design, steps, with_states)


BATCH_LANES = 4
"""Runs a ``BatchedLoop`` advances in lockstep per thread (bench/speed.py measures the choice)."""

LANE_TARGETS = {2: None, 4: "avx2", 8: "avx512f"}
"""Instruction set of the lane code per lane count: 2 lanes fit the SSE2 registers every x86-64 has,
4 the AVX2 ones, 8 the AVX-512 ones. Wider vectors change no result (the same IEEE operations lane by
lane, no FMA contraction); a CPU without the instruction set runs 2 lanes."""

_BATCH_DRIVER = Path(__file__).with_name("c") / "batch_driver.c"
_F0_HEAD = re.compile(r"^static int casadi_f0\(const casadi_real\*\* arg, casadi_real\*\* res, casadi_int\* iw, "
                      r"casadi_real\* w, int mem\) \{$")
_DECLARATION = re.compile(r"^casadi_real (a\d+(, a\d+)*);$")
_INPUT = re.compile(r"^(a\d+)=arg\[(\d+)\]\? arg\[\2\]\[(\d+)\] : 0;$")
_OUTPUT = re.compile(r"^if \(res\[(\d+)\]!=0\) res\[\1\]\[(\d+)\]=(a\d+);$")
_CONSTANT = re.compile(r"^(a\d+)=([-+0-9.eE]+);$")
_ASSIGN = re.compile(r"^a\d+=[^;]*;$")
# lane-wise calls of these functions; any other call, or a comparison, leaves the step unbatched
_CALLS = {"exp": 1, "log": 1, "sin": 1, "cos": 1, "tan": 1, "sqrt": 1, "fabs": 1, "tanh": 1, "atan": 1, "asin": 1,
          "acos": 1, "sinh": 1, "cosh": 1, "floor": 1, "ceil": 1, "erf": 1, "casadi_fmin": 2, "casadi_fmax": 2,
          "pow": 2, "atan2": 2, "fmod": 2}
_ALLOWED = re.compile(r"^[0-9_=().*/+\-eE ,;]*$")


def lane_step_source(source: str, name: str, lanes: int) -> str:
    """C of ``name(arg, res)``: CasADi's generated ``casadi_f0`` on vectors of ``lanes`` independent runs.

    CasADi writes an SX function's body as one statement per operation on scalar locals
    (``a012=(a003*a007);``, ``a000=arg[0]? arg[0][0] : 0;``, ``if (res[1]!=0) res[1][4]=a020;``).
    Here every local is a GCC vector of ``lanes`` doubles (one lane per run): +, -, *, / act lane by
    lane with IEEE rounding, library functions are called lane by lane, inputs are gathered from
    ``arg[j * lanes + lane]`` and outputs scattered to ``res[j * lanes + lane]``. Each lane performs
    the operations of the original function in its order, so it computes the same bits, while one
    vector instruction serves all lanes and the lanes' independent chains overlap.

    Parameters
    ----------
    source : str
        C that CasADi generated for one SX function (its only ``casadi_f0``).
    name : str
        Name of the C function written.
    lanes : int
        Lanes (2, 4 or 8).

    Returns
    -------
    str
        Static C: the vector type, the lane-wise helpers and ``int name(const casadi_real** arg, casadi_real** res)``.

    Raises
    ------
    ValueError
        When the body holds another kind of statement (a comparison, a call without a lane-wise
        version): such a step is not batched.

    Examples
    --------
    >>> x = ca.SX.sym("x")
    >>> src = generate_c(ca.Function("ncs_doc_sq", [x], [x * x + 1]))["ncs_doc_sq.c"]
    >>> [ln.strip() for ln in lane_step_source(src, "sq2", 2).splitlines()[-6:-3]]
    ['a0=ncs_sq(a0);', 'a1=ncs_splat(1.);', 'a0=(a0+a1);']
    """
    if lanes not in (2, 4, 8):
        raise ValueError(f"lanes = {lanes!r}: need 2, 4 or 8")
    lines = source.splitlines()
    heads = [i for i, ln in enumerate(lines) if _F0_HEAD.match(ln)]
    if len(heads) != 1 or "casadi_f1(" in source:
        raise ValueError("lane_step_source: need C with exactly one generated function casadi_f0")
    body = []
    used = set()
    for ln in lines[heads[0] + 1:]:
        text = ln.strip()
        if text == "}":
            break
        if text == "return 0;":
            body.append("  return 0;")
            continue
        decl, inp, outp, const = (p.match(text) for p in (_DECLARATION, _INPUT, _OUTPUT, _CONSTANT))
        if decl:
            body.append("  ncs_vec " + decl.group(1) + ";")
        elif inp:
            body.append(f"  {inp.group(1)}=ncs_load(arg + {inp.group(2)} * {lanes}, {inp.group(3)});")
        elif outp:
            body.append(f"  ncs_store(res + {outp.group(1)} * {lanes}, {outp.group(2)}, {outp.group(3)});")
        elif const:
            body.append(f"  {const.group(1)}=ncs_splat({const.group(2)});")
        elif _ASSIGN.match(text):
            expr = text.replace("casadi_sq(", "ncs_sq(")
            for fn in re.findall(r"\b([A-Za-z_]\w*)\(", expr):
                if fn != "ncs_sq" and fn not in _CALLS:
                    raise ValueError(f"lane_step_source: no lane-wise {fn}() (statement {text[:80]!r})")
                used.add(fn)
            stripped = re.sub(r"\b([A-Za-z_]\w*)\(", "(", expr)
            if not _ALLOWED.match(stripped.replace("a", "")):
                raise ValueError(f"lane_step_source: statement {text[:80]!r} is not arithmetic on locals")
            body.append("  " + re.sub(r"\b(exp|log|sin|cos|tan|sqrt|fabs|tanh|atan|asin|acos|sinh|cosh|floor|ceil|"
                                      r"erf|casadi_fmin|casadi_fmax|pow|atan2|fmod)\(", r"ncs_\1(", expr))
        else:
            raise ValueError(f"lane_step_source: statement {text[:80]!r} is not one operation on scalar locals")
    else:
        raise ValueError("lane_step_source: casadi_f0 has no end")
    lane_loop = f"for (l = 0; l < {lanes}; ++l)"
    head = [f"typedef casadi_real ncs_vec __attribute__((vector_size({8 * lanes})));",
            f"static inline ncs_vec ncs_load(const casadi_real** p, casadi_int i) {{ ncs_vec v; int l; "
            f"{lane_loop} v[l] = p[l] ? p[l][i] : 0; return v; }}",
            f"static inline void ncs_store(casadi_real** p, casadi_int i, ncs_vec v) {{ int l; "
            f"{lane_loop} if (p[l]) p[l][i] = v[l]; }}",
            f"static inline ncs_vec ncs_splat(casadi_real c) {{ ncs_vec v; int l; {lane_loop} v[l] = c; return v; }}",
            "static inline ncs_vec ncs_sq(ncs_vec x) { return x*x; }"]
    for fn in sorted(used - {"ncs_sq"}):
        c_fn = {"casadi_fmin": "fmin", "casadi_fmax": "fmax"}.get(fn, fn)
        if _CALLS[fn] == 1:
            head.append(f"static inline ncs_vec ncs_{fn}(ncs_vec x) {{ ncs_vec r; int l; {lane_loop} "
                        f"r[l] = {c_fn}(x[l]); return r; }}")
        else:
            head.append(f"static inline ncs_vec ncs_{fn}(ncs_vec x, ncs_vec y) {{ ncs_vec r; int l; {lane_loop} "
                        f"r[l] = {c_fn}(x[l], y[l]); return r; }}")
    code = head + [f"static int {name}(const casadi_real** arg, casadi_real** res) {{"] + body + ["}"]
    target = LANE_TARGETS[lanes]
    if target:
        # only this code uses the wider instructions; the driver checks the CPU before calling it
        code = ["#pragma GCC push_options", f'#pragma GCC target("{target}")', *code, "#pragma GCC pop_options"]
    return "\n".join(code) + "\n"


def _batch_source(step: ca.Function, key: str, lanes: int) -> tuple[str, bytes]:
    """(exported name, C source): ``step`` generated by CasADi, its lane version and the batched driver."""
    tag = hashlib.sha256(key.encode()).hexdigest()[:12]
    step_name = f"ncs_step_{tag}"
    renamed = ca.Function(step_name, step.sx_in(), step.call(step.sx_in()))
    generated = generate_c(renamed)[f"{step_name}.c"]
    name = f"ncs_loopb{lanes}_{tag}"
    step_b = f"ncs_stepb{lanes}_{tag}"
    target = LANE_TARGETS[lanes]
    fields = {"NAME": name, "STEPB": step_b, "S": step.size1_in(0), "NR": step.size1_in(1),
              "ND": step.size1_out(1), "LANES": lanes,
              "SUPPORTED": f'__builtin_cpu_supports("{target}")' if target else "1"}
    driver = fill_placeholders(_BATCH_DRIVER.read_text(), fields, "simulation/c/batch_driver.c")
    return name, (generated + "\n" + lane_step_source(generated, step_b, lanes) + "\n" + driver).encode()


class BatchedLoop:
    """Many runs of the compiled loop in lockstep, ``lanes`` at a time, called through ctypes.

    ``run(states0, R, D)`` advances B runs (any B) for ``R.shape[1]`` samples with a shared
    reference and one disturbance row per run. Every run equals ``CompiledLoop.run`` of that run
    bit for bit (``simulation/c/batch_driver.c``); the gain is throughput: one run's step is a chain
    of dependent operations, the lanes' chains overlap.

    Parameters
    ----------
    design : Design
        The design whose loop is compiled.
    lanes : int
        Runs advanced together per call of the step: 2, 4 or 8 (default ``BATCH_LANES``; 2 on a CPU
        without the instruction set of ``LANE_TARGETS[lanes]``; ``self.lanes`` says which).
    directory : Path, optional
        Cache directory.

    Raises
    ------
    ValueError
        When ``lanes`` is not 2, 4 or 8, or the step has no lane-wise form (``lane_step_source``).

    Examples
    --------
    >>> from ncskit.design import initial_loop_state, pendulum_design
    >>> design = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
    >>> S0 = np.stack([initial_loop_state(design)] * 3)
    >>> final, diags = BatchedLoop(design, lanes=2).run(S0, np.zeros((3, 5)), np.zeros((3, 5)))
    >>> final.shape, diags.shape[:2]
    ((3, 152), (3, 5))
    """

    def __init__(self, design, lanes: int = BATCH_LANES, directory: Path | None = None):
        step = loop_step(design)
        if lanes not in LANE_TARGETS:
            raise ValueError(f"lanes = {lanes!r}: need one of {sorted(LANE_TARGETS)}")
        while True:
            name, source = _batch_source(step, design.hash, lanes)
            self.path = _build(name, source, design.hash, directory)
            lib = ctypes.CDLL(str(self.path))
            if getattr(lib, f"{name}_supported")() or lanes == 2:
                break
            lanes = 2  # this CPU lacks the wider vectors: the SSE2 lanes every x86-64 CPU has
        self.lanes = lanes
        dp = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
        self._run = getattr(lib, f"{name}_runb")
        self._run.restype = ctypes.c_int
        self._run.argtypes = [ctypes.c_longlong, ctypes.c_longlong, dp, dp, dp, dp, dp, dp]
        work = getattr(lib, f"{name}_work_b")
        work.restype = ctypes.c_longlong
        self._n_w = int(work())
        self.size, self.n_ref, self.n_diag = step.size1_in(0), step.size1_in(1), step.size1_out(1)

    def run(self, states0, R, D):
        """Advance B runs for ``N = R.shape[1]`` samples.

        Parameters
        ----------
        states0 : array_like
            (B, size): each run's loop state.
        R : array_like
            Reference rows shared by the runs, shape (n+1, N).
        D : array_like
            (B, N): each run's disturbance samples.

        Returns
        -------
        final : numpy.ndarray
            (B, size): each run's state after the N samples.
        diags : numpy.ndarray
            (B, N, n_diag): each run's diagnostics per sample (``diag_layout``).

        Raises
        ------
        ValueError
            When the shapes do not fit the loop.

        Examples
        --------
        >>> from ncskit.design import initial_loop_state, pendulum_design
        >>> design = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
        >>> loop = BatchedLoop(design, lanes=2)
        >>> loop.run(initial_loop_state(design)[None], np.zeros((3, 4)), np.zeros((1, 4)))[1].shape
        (1, 4, 14)
        """
        S0 = np.ascontiguousarray(np.asarray(states0, dtype=float))
        R = np.asarray(R, dtype=float)
        D = np.ascontiguousarray(np.asarray(D, dtype=float))
        if S0.ndim != 2 or S0.shape[1] != self.size or R.ndim != 2 or R.shape[0] != self.n_ref \
                or D.shape != (S0.shape[0], R.shape[1]):
            raise ValueError(f"batched loop: states0 is {S0.shape} (need (B, {self.size})), R is {R.shape} "
                             f"(need ({self.n_ref}, N)), D is {D.shape} (need (B, N))")
        B, N = D.shape
        final = np.empty((B, self.size))
        diags = np.empty((B, N, self.n_diag))
        w = np.empty(self._n_w)
        if self._run(N, B, S0, np.ascontiguousarray(R.T), D, final, diags, w):
            raise RuntimeError(f"{self.path}: the batched loop step failed")
        return final, diags
