"""The README's first code block holds exactly the two commands that .ci/run runs."""

import re
from pathlib import Path

import pytest
from conftest import ONE_THREAD

ROOT = Path(__file__).resolve().parents[1]


def test_readme_commands_are_the_ci_commands():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"```\n(.*?)```", readme, re.S).group(1).strip().splitlines()
    assert len(block) == 2
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    tail = [line for line in ci if line and not line.startswith("#")][-2:]
    assert tail == block


#: appended to the README's API block (which runs its sweeps serially, to keep the test
#: cheap): one task through the default process pool, so that the script still shows that
#: a plain script without a ``__main__`` guard is not re-run by the spawned worker
POOL_CHECK = """
from hybrid_opt.runtime.executor import run_map
print("pool:", run_map(abs, [-3], workers=1))
"""


@pytest.mark.slow
def test_readme_python_api_block_runs_as_a_plain_script(tmp_path):
    """The guide's API block, run as a user would: a script without a __main__ guard (the
    process pool of :data:`POOL_CHECK` must not re-run it in its worker). Single-threaded
    BLAS: the block's matrices are at most 4 x 4, where OpenBLAS threads only spin."""
    import os
    import subprocess
    import sys

    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Python API"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert "if __name__" not in code and "ho.optimal_gamma(" in code
    script = tmp_path / "api.py"
    script.write_text(code + POOL_CHECK)
    env = {**os.environ, **ONE_THREAD}
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    block, pool = done.stdout.rsplit("pool:", 1)
    assert "True" in block  # the common certificate on [0, 500] holds
    assert pool.strip() == "[3]" and "pool:" not in block, done.stdout  # the block ran once
