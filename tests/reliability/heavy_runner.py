"""Run command lines of the sweep in one interpreter under a memory and a time limit; print JSON results.

``python heavy_runner.py CASES.json`` reads ``[{"name", "argv", "cwd"}, ...]``. After importing ncskit (every
layer and command) it
limits its own address space to what it uses then plus ``LIMIT_BYTES`` (so the limit measures the work, not
the libraries), and runs each command line with ``ncskit.cli.main`` under a ``TIME_LIMIT``-second alarm. A
command that hits either limit is reported as such instead of finishing; one JSON object per case is printed:
``{"name", "status", "stderr", "seconds"}``.
"""
import contextlib
import io
import json
import os
import resource
import signal
import sys
import time
import warnings

LIMIT_BYTES = 2**30
TIME_LIMIT = 10


class _Timeout(BaseException):
    """Raised by the alarm: not an Exception, so the command line's boundary does not report it as bad input."""


def _alarm(signum, frame):
    raise _Timeout()


def main(path: str) -> None:
    import importlib

    from ncskit.cli import COMMANDS
    from ncskit.cli import main as ncskit_main

    # every library a command loads is loaded before the limits: they measure the work, not the imports
    for name in ("ncskit.design", "ncskit.verification", "ncskit.simulation", "ncskit.export", "ncskit.export.fmu",
                 *(f"ncskit.commands.{c}" for c in COMMANDS)):
        importlib.import_module(name)

    page = resource.getpagesize()
    with open("/proc/self/statm") as fh:
        used = int(fh.read().split()[0]) * page
    resource.setrlimit(resource.RLIMIT_AS, (used + LIMIT_BYTES, used + LIMIT_BYTES))
    signal.signal(signal.SIGALRM, _alarm)
    cases = json.loads(open(path).read())
    results = []
    for case in cases:
        os.chdir(case["cwd"])
        err = io.StringIO()
        start = time.perf_counter()
        signal.alarm(TIME_LIMIT)
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()), \
                    warnings.catch_warnings():
                warnings.simplefilter("ignore")
                status = ncskit_main(case["argv"])
        except _Timeout:
            status = "timeout"
        except MemoryError:
            status = "memory limit"
        finally:
            signal.alarm(0)
        results.append({"name": case["name"], "status": status, "stderr": err.getvalue(),
                        "seconds": time.perf_counter() - start})
    print(json.dumps(results))


if __name__ == "__main__":
    main(sys.argv[1])
