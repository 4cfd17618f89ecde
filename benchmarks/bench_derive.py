"""How long derivations and the ledger take (run on demand: python benchmarks/bench_derive.py).

Prints the cold (first, in-process) derivation time of every model, the time of
`check` on all models cold and from the on-disk cache, and for the N-DOF models the
ratio of the naive route (fully symbolic derivation, then numbers) to the route the
toolkit takes (numbers substituted in exact rationals first), measured in this run.
"""

import os
import subprocess
import sys
import tempfile
import time

from symbolic.engine import derive
from symbolic.models import MODELS, NDOF, get_spec
from symbolic.numeric import numeric_model


def timed(fn):
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def main() -> None:
    print("cold symbolic derivation per model")
    for model_id in MODELS:
        if model_id in NDOF:
            continue
        print(f"  {model_id:<24} {timed(lambda m=model_id: derive(get_spec(m))):7.2f} s")
    print("N-DOF: numbers first (toolkit) vs symbolic first (naive)")
    for model_id, dof in (("rigid-ndof-linear", 2), ("rigid-ndof-nonlinear", 1),
                          ("rigid-ndof-linear", 3), ("rigid-ndof-nonlinear", 3)):
        fast = timed(lambda m=model_id, d=dof: numeric_model(m, preset="2.33", dof=d))
        line = f"  {model_id:<22} N={dof}: numbers first {fast:6.2f} s"
        if (model_id, dof) in (("rigid-ndof-linear", 2), ("rigid-ndof-nonlinear", 1)):
            slow = timed(lambda m=model_id, d=dof: derive(get_spec(m, d)))
            line += f", symbolic first {slow:6.2f} s, ratio {slow / fast:5.1f}x"
        print(line)
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, HYBRID_OPT_CACHE=tmp)
        cmd = [sys.executable, "-m", "hybrid_opt.cli", "check", "--json"]
        cold = timed(lambda: subprocess.run(cmd, env=env, capture_output=True, check=True))
        warm = timed(lambda: subprocess.run(cmd, env=env, capture_output=True, check=True))
    print(f"check (all models, whole process): cold {cold:.2f} s, cached {warm:.2f} s, "
          f"ratio {cold / warm:.1f}x")


if __name__ == "__main__":
    main()
