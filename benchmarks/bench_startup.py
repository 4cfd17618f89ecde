"""CPU cost of starting the toolkit: ``import hybrid_opt`` and ``hybrid-opt --help`` beside
``python -c pass`` (the interpreter alone) and an eager import of the numerics (the naive
baseline: what every start cost before the names were imported on first use).

Run on demand (not a test)::

    python benchmarks/bench_startup.py [--repeat 7]

Each command runs in a fresh interpreter; the CPU time (user + system) of the child is
measured with ``resource.getrusage(RUSAGE_CHILDREN)``, the median of ``--repeat`` runs is
printed.  Goals (issue 21): ``--help`` under 0.3 s of CPU, ``import hybrid_opt`` under 0.5 s.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CASES = {
    "python -c pass": "pass",
    "import hybrid_opt": "import hybrid_opt",
    "hybrid-opt --help": ("import sys\nfrom hybrid_opt.cli import main\nsys.argv = "
                          "['hybrid-opt', '--help']\ntry:\n    main()\nexcept SystemExit:\n"
                          "    pass"),
    "eager numerics (baseline)": ("import hybrid_opt.analysis.stability, hybrid_opt.design, "
                                  "hybrid_opt.simulate"),
}


def cpu_seconds(code: str) -> float:
    """CPU seconds (user + system) of one fresh interpreter running ``code``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    subprocess.run([sys.executable, "-c", code], check=True, stdout=subprocess.DEVNULL,
                   env=env)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    med = {name: statistics.median(cpu_seconds(code) for _ in range(args.repeat))
           for name, code in CASES.items()}
    base = med["eager numerics (baseline)"]
    print(f"{'start':<28} {'CPU s (median)':>15} {'vs eager':>10}")
    for name, t in med.items():
        print(f"{name:<28} {t:15.3f} {base / t:9.1f}x")


if __name__ == "__main__":
    main()
