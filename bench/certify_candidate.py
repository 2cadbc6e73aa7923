"""Wall time of ``certify`` on a synthesis candidate: the design with controller.k scaled, after one certify of the
design itself in the same process (the plant's interval bounds and the compiled LMI programs are then paid, as in
a search).

    .venv/bin/python bench/certify_candidate.py [FILE ...]

Prints one line per design, ``CERTIFY_CANDIDATE file=<f> median=<s> min=<s> max=<s> ratio_to_first=<r>``: the
median, least and largest wall time over six candidates (k x 0.9 ... 1.2), and the median's ratio to the first
certify of the design measured in the same run. Without arguments: the pendulum and the Duffing start design.
"""
from __future__ import annotations

import dataclasses
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FACTORS = (1.05, 1.1, 1.15, 1.2, 0.9, 0.95)


def main(paths) -> None:
    from ncskit.design import load_design
    from ncskit.verification import certify

    for path in paths or [str(ROOT / "examples/pendulum.toml"), str(ROOT / "bench/synthesis_duffing.toml")]:
        design = load_design(path)
        t = time.perf_counter()
        certify(design)
        first = time.perf_counter() - t
        walls = []
        for f in FACTORS:
            cand = dataclasses.replace(design, controller=dataclasses.replace(design.controller, k=design.controller.k * f))
            t = time.perf_counter()
            certify(cand)
            walls.append(time.perf_counter() - t)
        med = statistics.median(walls)
        print(f"CERTIFY_CANDIDATE file={Path(path).name} median={med:.2f} min={min(walls):.2f} max={max(walls):.2f} "
              f"ratio_to_first={med / first:.2f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
