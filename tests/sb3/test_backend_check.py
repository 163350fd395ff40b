"""``backend = "jax"`` is checked against the installed libraries when the config is checked.

Issue 24, finding 9: with stable-baselines3 2.9.2 (the newest the package index here carries),
``backend = "jax"`` passed ``acg config check`` and then failed every transfer ("needs
stable-baselines3 >= 2.10"). Now ``acg config check``, ``acg plan``, ``acg study`` (of a method
that transfers) and ``acg train`` refuse it with one line naming the version needed, before
anything is written; ``acg baseline scratch`` (no prior to open) still runs on JAX.
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import pytest
from acg_sb3 import TD3Learner
from acg_sb3.backends import SAFE_LOAD_SB3, jax_available, jax_loads_safely

from acg_core.errors import OptionError
from acg_core.testing.kit import Project

NO_JAX = not jax_available()
SAFE = not NO_JAX and jax_loads_safely()
SB3 = metadata.version("stable-baselines3")
needs_old_sb3 = pytest.mark.skipif(
    NO_JAX or SAFE,
    reason=(
        "sbx-rl / jax not installed (extra acg[jax])"
        if NO_JAX
        else f"stable-baselines3 {SB3} opens SBX priors safely (>= {SAFE_LOAD_SB3}): "
        "backend = 'jax' is served, nothing to refuse"
    ),
)
JAX_TD3 = {"learner": {"name": "td3", "backend": "jax"}}


def _one_line_refusal(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    return lines[0]


@pytest.mark.slow
@needs_old_sb3
@pytest.mark.parametrize(
    "command",
    [
        ("config", "check", "CONFIG"),
        ("plan", "CONFIG", "--out", "run"),
        ("baseline", "direct", "CONFIG", "--out", "run"),
        ("study", "CONFIG", "--out", "run", "--seeds", "1"),
    ],
    ids=["config-check", "plan", "direct", "study"],
)
def test_jax_without_the_safe_load_is_refused_before_anything_runs(
    tmp_path: Path, command: tuple[str, ...]
) -> None:
    project = Project(tmp_path, "tiny-pendulum", **JAX_TD3)
    done = project.acg_process(*command)
    assert done.returncode == 2, done.stdout + done.stderr
    line = _one_line_refusal(done.stderr)
    assert line.startswith("acg: error: ")
    assert "acg.toml: learner.backend = 'jax'" in line
    assert f"stable-baselines3 >= {SAFE_LOAD_SB3}" in line
    assert f"installed: {SB3}" in line
    assert "'torch'" in line  # what is accepted
    assert not project.path("run").exists()


@needs_old_sb3
def test_the_learner_refuses_only_what_transfers() -> None:
    learner = TD3Learner(backend="jax")  # options alone are valid: a scratch attempt runs
    learner.check_libraries(transfers=False)
    with pytest.raises(OptionError) as err:
        learner.check_libraries(transfers=True)
    assert err.value.key == "backend" and err.value.value == "jax"
    TD3Learner(backend="torch").check_libraries(transfers=True)


def test_jax_without_sbx_is_refused_at_config_check(tmp_path: Path, monkeypatch) -> None:
    import acg_sb3.backends

    monkeypatch.setattr(acg_sb3.backends, "jax_available", lambda: False)
    project = Project(tmp_path, "tiny-pendulum", **JAX_TD3)
    done = project.acg("config", "check", "CONFIG")
    assert done.exit_code == 2, done.output
    assert "learner.backend = 'jax'" in done.output
    assert "pip install 'acg[jax]'" in done.output


@pytest.mark.slow
@needs_old_sb3
def test_the_scratch_baseline_still_runs_on_jax(tmp_path: Path) -> None:
    project = Project(tmp_path, "tiny-pendulum", **JAX_TD3)
    done = project.acg_process(
        "baseline", "scratch", "CONFIG", "--out", "run", "--scratch-tasks", "target", "--plain"
    )
    assert done.returncode == 0, done.stderr
    assert project.path("run", "scratch.json").exists()
