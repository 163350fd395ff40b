"""Running ``acg`` on the test env package (tests/gym/acg_testenvs) in a subprocess: the
package is found by the run and by its workers (process pool, Ray) through ``PYTHONPATH``, as a
researcher's own package would be once installed."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

from acg_core.testing.kit import acg_process, environment

#: the folder holding the test package
HERE = Path(__file__).parent


def package_acg(*args: str | Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """``acg ARGS`` in a subprocess with tests/gym first on ``PYTHONPATH``; it must exit 0."""
    pythonpath = os.pathsep.join([str(HERE), environment()["PYTHONPATH"]])
    res = acg_process(*args, env={"PYTHONPATH": pythonpath}, timeout=timeout)
    assert res.returncode == 0, res.stdout + res.stderr
    return res


def package_plan(config: Path, out: Path) -> dict[str, Any]:
    """``acg plan CONFIG --out OUT --plain`` on the package; its curriculum.json."""
    package_acg("plan", config, "--out", out, "--plain")
    return json.loads((out / "curriculum.json").read_text())
