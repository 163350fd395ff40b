"""``--executor`` / ``[run] executor`` and the Ray options: bad input is exit 2 and one line,
and nothing is stored."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.config.loader import parse_config
from acg_core.errors import ConfigError
from acg_core.testing.kit import environment, toy_config

runner = CliRunner()
TOY = Path(__file__).resolve().parents[2] / "examples" / "toy.toml"


def _one_error_line(res) -> str:
    lines = res.stderr.strip().splitlines()
    assert res.exit_code == 2, res.output
    assert len(lines) == 1 and "Traceback" not in res.output, res.stderr
    return lines[0]


def test_unknown_executor_is_exit_2(tmp_path):
    res = runner.invoke(
        app, ["plan", str(TOY), "--out", str(tmp_path / "run"), "--executor", "spark"]
    )
    line = _one_error_line(res)
    assert "--executor = 'spark': unknown executor (accepted: 'local' or 'ray')" in line
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("executor", "spark", "run.executor = 'spark': unknown executor"),
        ("cpus_per_attempt", 0, "run.cpus_per_attempt = 0: must be a number > 0"),
        ("attempt_timeout", -1, "run.attempt_timeout = -1: must be a number > 0"),
        ("ray_address", "", "run.ray_address = '': must be a cluster address"),
    ],
)
def test_bad_run_options_name_file_key_and_value(key, value, message):
    data = toy_config({"x": 0}, {"x": 1}, run={key: value})
    with pytest.raises(ConfigError, match="^t.toml: " + message.replace(".", r"\.")):
        parse_config(data, path="t.toml")


def test_execution_options_are_not_in_the_fingerprint():
    plain = parse_config(toy_config({"x": 0}, {"x": 1}))
    ray = parse_config(
        toy_config(
            {"x": 0},
            {"x": 1},
            run={"executor": "ray", "cpus_per_attempt": 2, "attempt_timeout": 60},
        )
    )
    assert (ray.executor, ray.cpus_per_attempt, ray.attempt_timeout) == ("ray", 2.0, 60.0)
    assert ray.fingerprint() == plain.fingerprint()


def test_missing_ray_is_exit_2_with_the_install_command(tmp_path):
    code = (
        "import sys; sys.modules['ray'] = None; sys.argv = ['acg'] + sys.argv[1:]; "
        "from acg_core.cli import main; main()"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, "plan", str(TOY), "--out", "run", "--executor", "ray"],
        cwd=tmp_path,
        env=environment(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and 'pip install "acg[ray]"' in lines[0], done.stderr
    assert not (tmp_path / "run").exists()


def test_unreachable_cluster_is_exit_2_and_stores_nothing(tmp_path):
    pytest.importorskip("ray")
    res = runner.invoke(
        app,
        [
            "plan",
            str(TOY),
            "--out",
            str(tmp_path / "run"),
            "--executor",
            "ray",
            "--ray-address",
            "127.0.0.1:1",
        ],
    )
    line = _one_error_line(res)
    assert "run.ray_address = '127.0.0.1:1': cannot connect to a Ray cluster" in line
    assert not (tmp_path / "run").exists()
