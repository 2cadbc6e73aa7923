"""The loop rollout as compiled C: CasADi code generation, gcc, and an on-disk cache.

``compiled_rollout(design)`` generates C for ``loop_step(design).mapaccum(K)`` (a serial loop
over K samples; the C size does not grow with K), compiles it with gcc into a shared library and
loads it with ``casadi.external``. The library is cached under

    $NCSKIT_CACHE or ~/.cache/ncskit, in compiled/<design hash[:16]>-K<K>-<source hash[:12]>.so

so a second process with the same design (and the same CasADi-generated source) loads it
without compiling. The generated C is written next to it. Compilation goes to a temporary file
first and is renamed into place, so concurrent processes never load a half-written library.

The compiled rollout evaluates exactly the same SX graph as ``design.loop_rollout``; only the
evaluator differs (machine code instead of CasADi's virtual machine), so results agree to
floating-point rounding (no fast-math flags are used).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from ncskit.design.closed_loop import loop_step

__all__ = ["compiled_rollout", "CompiledRollout", "cache_dir", "compile_function", "CFLAGS"]

CFLAGS = ("-O3", "-fno-math-errno", "-fno-trapping-math", "-fPIC", "-shared")
"""IEEE-preserving optimisation flags (no -ffast-math: NaN/inf of diverging runs stay visible)."""

_LOADED: dict[str, ca.Function] = {}


def cache_dir() -> Path:
    """Root of the compiled-library cache ($NCSKIT_CACHE, else ~/.cache/ncskit)."""
    root = os.environ.get("NCSKIT_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "ncskit"


def _compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        raise ValueError("compiled backend: no C compiler found (install gcc or set CC); use backend='vm'")
    return cc


def compile_function(fun: ca.Function, key: str, directory: Path | None = None) -> ca.Function:
    """Generate C for ``fun``, compile it (cached under ``key``) and load it as an external.

    Parameters
    ----------
    fun : casadi.Function
    key : str
        Cache key prefix (for instance the design hash); the source hash is appended.
    directory : Path, optional
        Cache directory (default ``cache_dir() / "compiled"``).
    """
    directory = Path(directory) if directory is not None else cache_dir() / "compiled"
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:  # unwritable home: fall back to a per-machine temporary cache
        directory = Path(tempfile.gettempdir()) / "ncskit-cache" / "compiled"
        directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="ncskit-cg-") as tmp:
        cname = f"{fun.name()}.c"
        cwd = os.getcwd()
        os.chdir(tmp)
        try:
            cg = ca.CodeGenerator(cname, {"with_header": False})
            cg.add(fun)
            cg.generate()
        finally:
            os.chdir(cwd)
        source = (Path(tmp) / cname).read_bytes()
        src_hash = hashlib.sha256(source + " ".join(CFLAGS).encode() + ca.__version__.encode()).hexdigest()
        stem = f"{key[:16]}-{fun.name()}-{src_hash[:12]}"
        lib = directory / f"{stem}.so"
        if str(lib) in _LOADED:
            return _LOADED[str(lib)]
        if not lib.exists():
            c_path = directory / f"{stem}.c"
            c_path.write_bytes(source)
            fd, partial = tempfile.mkstemp(prefix=stem, suffix=".so.part", dir=directory)
            os.close(fd)
            cmd = [_compiler(), *CFLAGS, str(c_path), "-o", partial, "-lm"]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                Path(partial).unlink(missing_ok=True)
                raise ValueError(f"compiled backend: {' '.join(cmd)} failed: {proc.stderr.strip()[:500]}")
            os.replace(partial, lib)
    ext = ca.external(fun.name(), str(lib))
    _LOADED[str(lib)] = ext
    return ext


class CompiledRollout:
    """Drop-in for ``design.LoopRollout`` evaluated by a compiled mapaccum.

    ``(state0, R, D) -> (states, diags)``: R is (n+1, N), D is (1, N) (or (B, ...) via ``batch``).
    The last chunk is padded with zeros and cut (the loop is causal, so padding after the horizon
    does not change any reported sample).

    Parameters
    ----------
    design : Design
    steps : int
        Horizon N in samples.
    chunk : int
        Samples per call of the compiled mapaccum.
    with_states : bool
        Return every loop state (254 x N doubles for the pendulum; converting them to numpy costs
        about as much as computing them). With ``False`` only the final state is returned, as a
        single column (``None`` when the last chunk was padded).
    """

    def __init__(self, design, steps: int, chunk: int = 2000, with_states: bool = True):
        if int(steps) != steps or steps < 1:
            raise ValueError(f"steps = {steps!r}: need an integer >= 1")
        self.design = design
        self.steps = int(steps)
        self.size = int(min(chunk, self.steps))
        self.with_states = bool(with_states)
        self.chunk = compile_function(rollout_function(design, self.size, self.with_states), design.hash)

    def __call__(self, state0, R, D):
        R = np.atleast_2d(np.asarray(R, dtype=float))
        D = np.atleast_2d(np.asarray(D, dtype=float))
        if R.shape[1] != self.steps or D.shape[1] != self.steps:
            raise ValueError(f"reference/disturbance have {R.shape[1]}/{D.shape[1]} columns; "
                             f"rollout has {self.steps} steps")
        K = self.size
        total = -(-self.steps // K) * K
        Rp = np.zeros((R.shape[0], total))
        Rp[:, : self.steps] = R
        Dp = np.zeros((1, total))
        Dp[:, : self.steps] = D
        s = ca.DM(np.asarray(state0, dtype=float))
        states, diags = [], []
        for k in range(0, total, K):
            X, G = self.chunk(s, Rp[:, k:k + K], Dp[:, k:k + K])
            diags.append(G.full())
            if self.with_states:
                states.append(X.full())
                s = X[:, -1]
            else:
                s = X
        G = np.hstack(diags)[:, : self.steps]
        if self.with_states:
            return np.hstack(states)[:, : self.steps], G
        # the final state after N samples is known only when the last chunk was not padded
        return (np.array(s.full()) if total == self.steps else None), G


def rollout_function(design, K: int, with_states: bool = True) -> ca.Function:
    """``(state0, R, D) -> (states or final state, diags)`` over K samples: loop_step's mapaccum.

    Parameters
    ----------
    design : Design
    K : int
        Samples per call.
    with_states : bool
        First output all K states (``size x K``) or only the last one (``size x 1``).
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


_ROLLOUTS: dict[tuple, CompiledRollout] = {}


def compiled_rollout(design, steps: int, chunk: int = 2000, with_states: bool = True) -> CompiledRollout:
    """The loop over ``steps`` samples through compiled C (see ``CompiledRollout``).

    Kept per (design hash, steps, chunk, with_states) in this process, so that repeated runs do not
    regenerate and re-hash the C source (about 0.2 s for the pendulum) before finding the cached library.
    """
    key = (design.hash, int(steps), int(chunk), bool(with_states))
    if key not in _ROLLOUTS:
        _ROLLOUTS[key] = CompiledRollout(design, steps, chunk, with_states)
    return _ROLLOUTS[key]
