"""The test kit (acg_core.testing.kit): presets that acg accepts, TOML that reads back as the
data, and the two runners."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from acg_core.testing.kit import (
    PRESETS,
    Project,
    acg,
    acg_process,
    config,
    environment,
    error_line,
    isolated_manager,
    on_a_terminal,
    to_toml,
    write_config,
)

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_every_preset_passes_config_check_and_its_toml_reads_back(preset, tmp_path):
    path = write_config(tmp_path, preset)
    assert tomllib.loads(path.read_text()) == PRESETS[preset]
    done = acg("config", "check", path)
    assert done.exit_code == 0, done.output
    assert f"{path}: ok" in done.output


def test_the_toy_preset_is_the_dry_run_example_without_its_delay():
    example = tomllib.loads((ROOT / "examples" / "toy.toml").read_text())
    example["learner"]["seconds_per_eval"] = 0.0
    assert config("toy") == example


def test_overrides_merge_deeply_and_none_removes_a_key():
    data = config("toy", run={"seed": 7, "initial_budget": None}, learner={"noise": 0.1})
    assert data["run"]["seed"] == 7 and "initial_budget" not in data["run"]
    assert data["run"]["budget"] == PRESETS["toy"]["run"]["budget"]
    assert data["learner"]["noise"] == 0.1 and data["learner"]["name"] == "toy"
    assert "noise" not in PRESETS["toy"]["learner"]  # the preset itself is untouched
    with pytest.raises(KeyError, match="unknown preset 'toys'"):
        config("toys")


def test_toml_writes_nested_tables_inline_and_curricula_as_sections():
    data = {
        "run": {"seed": 1, "ok": True, "x": -1e9, "name": 'a "b"'},
        "space": {"initial": {"x": 0.0}, "values": [1, 2]},
        "curricula": {"uniform": {"budget": 10}},
    }
    text = to_toml(data)
    assert "[curricula.uniform]" in text
    assert tomllib.loads(text) == data


def test_a_bad_preset_value_is_refused_by_acg_with_one_line(tmp_path):
    project = Project(tmp_path, "toy", run={"budget": -5})
    done = project.acg("config", "check", "CONFIG")
    assert done.exit_code == 2
    assert "run.budget" in done.output and "Traceback" not in done.output


@pytest.mark.slow
def test_in_process_and_subprocess_runs_give_the_same_curriculum(tmp_path):
    project = Project(tmp_path, "toy", space={"n": 3, "target": {"x": 2.0, "y": 2.0}})
    done = project.acg("plan", "CONFIG", "--out", "a", "--plain")
    assert done.exit_code == 0, done.output
    ran = project.acg_process("plan", "CONFIG", "--out", "b", "--plain", timeout=300)
    assert ran.returncode == 0, ran.stderr
    a = json.loads(project.path("a", "curriculum.json").read_text())
    b = json.loads(project.path("b", "curriculum.json").read_text())
    assert [s["label"] for s in a["curriculum"]] == [s["label"] for s in b["curriculum"]]
    assert a["curriculum"][-1]["label"] == "2-2"


def test_the_subprocess_environment_puts_this_checkout_first():
    env = environment({"EXTRA": "1"})
    first = env["PYTHONPATH"].split(":")[:2]
    assert first == [str(ROOT), str(ROOT / "plugins")]
    assert env["EXTRA"] == "1"
    assert "EXTRA" not in environment({"EXTRA": "1"}, without=["EXTRA"])
    done = acg_process("--help", timeout=120)
    assert done.returncode == 0 and "plan" in done.stdout


def test_the_isolated_manager_has_only_the_plugins_it_was_given():
    names = {c.name for c in isolated_manager().components("parametriser")}
    assert names == {"toy"}


def test_error_line_returns_the_refusal_and_fails_on_anything_else(tmp_path):
    refused = acg("config", "check", tmp_path / "missing.toml")
    assert error_line(refused).startswith("acg: error: ")
    accepted = acg("config", "check", write_config(tmp_path, "toy"))
    with pytest.raises(AssertionError):
        error_line(accepted)  # exit 0 is no refusal


def test_on_a_terminal_shows_what_acg_writes_to_a_terminal_without_escape_codes():
    """``acg --help`` on a terminal is drawn in colour (rich); what the kit gives back is its
    text alone."""
    seen = on_a_terminal("--help", timeout=60)
    text = "".join(chunk for _, chunk in seen)
    assert "Usage" in text and "plan" in text, text
    assert "\x1b" not in text, repr(text[:300])
