"""docs/curricula.md and examples/hard-syllabus.toml stay true: the documented plugin passes the
contract and runs as a method, every workaround of ``_compat`` is in the docs' table, and the
example's comment describes what the configuration does."""

from __future__ import annotations

import re
import shlex
import sys
import types
from pathlib import Path

from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.config.resolve import load_config
from acg_core.storage.directory import study_fingerprint
from acg_core.testing import check_curriculum

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "curricula.md").read_text()


def _example_module(monkeypatch) -> types.ModuleType:
    block = next(
        b for b in re.findall(r"```python\n(.*?)```", DOC, flags=re.S) if "class Hardest" in b
    )
    module = types.ModuleType("my_curricula")
    monkeypatch.setitem(sys.modules, "my_curricula", module)  # pickled by reference
    exec(compile(block, "docs/curricula.md", "exec"), module.__dict__)
    return module


def test_the_documented_curriculum_passes_the_contract_and_is_a_method(
    toy_manager, tmp_path, monkeypatch
):
    from acg_core.config.loader import parse_config
    from acg_core.session.run import run_method
    from acg_core.testing.kit import toy_config

    module = _example_module(monkeypatch)
    check_curriculum(module.HardestUnsolved())
    toy_manager.register(module, "my_curricula")
    data = toy_config({"x": 0.0, "y": 0.0}, {"x": 2.0, "y": 2.0}, run={"scratch_budget": 5000})
    data["study"] = {"methods": ["plan", "hardest"], "curriculum_budget": 3000}
    result = run_method(parse_config(data, "c.toml"), tmp_path, "hardest", manager=toy_manager)
    assert result.method == "hardest" and result.totals.search_timesteps <= 3000


def test_every_workaround_is_in_the_docs_table():
    from acg_syllabus import _compat

    for name in ("draw", "plr_step", "import_syllabus", "quietly"):
        assert f"`_compat.{name}`" in DOC, name
        assert name in (_compat.__doc__ or ""), name
    for upstream in (
        "LearningProgress",
        'replay_schedule="proportionate"',
        "integer task labels",
        "update_on_step",
        "TaskWrapper.reset(seed=...)",
        "SimulatedAnnealing",
        'np.seterr(all="raise")',
        "SequentialCurriculum.sample",
        "ShareableList",
    ):
        assert upstream in DOC, upstream


def test_the_hard_syllabus_example_does_what_its_comment_says():
    path = ROOT / "examples" / "hard-syllabus.toml"
    text = path.read_text()
    cfg = load_config(path)
    hard = load_config(ROOT / "examples" / "hard.toml")
    # "the hard family (examples/hard.toml, unchanged)": it resumes hard.toml's study
    assert study_fingerprint(cfg.to_dict()) == study_fingerprint(hard.to_dict())
    commands = " ".join(
        line.lstrip("# ").rstrip("\\").strip() for line in text.splitlines() if line.startswith("#")
    )
    study = re.search(r"acg study (.*?) acg report", commands)
    assert study is not None
    args = shlex.split(study.group(1))
    methods = args[args.index("--methods") + 1].split(",")
    assert set(methods) <= set(cfg.methods)
    copied = re.search(r"cp -r (\S+) ", commands)
    assert copied is not None and (ROOT / copied.group(1) / "study.json").exists()
    res = CliRunner().invoke(app, ["config", "check", str(path)])
    assert res.exit_code == 0, res.output
