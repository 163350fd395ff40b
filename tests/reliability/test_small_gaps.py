"""The smaller gaps of issue 12 (item 8): bounded integers, an empty --out, --workers capped,
a plugin calling sys.exit at import, usage errors as one line. (Close ``space.values`` and
``plugins check --budget 0`` are rows of ``test_bad_input_table.py``.)"""

from __future__ import annotations

import importlib.metadata as md
import tomllib

import pytest

from acg_core.plugin import manager as manager_module
from acg_core.plugin.manager import PluginManager
from acg_core.testing.kit import acg_process

from .helpers import one_error_line, write_toy


@pytest.mark.parametrize(
    ("run", "args", "named"),
    [
        ("initial_budget = 9223372036854775808", (), "run.initial_budget = 9223372036854775808"),
        ("max_budget = 99999999999999999999", (), "run.max_budget"),
        ("workers = 100000", (), "run.workers = 100000"),
        ("", ("--workers", "100000"), "--workers = 100000"),
        ("", ("--out", ""), "--out = ''"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, run, args, named):
    cfg = write_toy(tmp_path, run=tomllib.loads(run))  # the case's [run] lines
    out = () if "--out" in args else ("--out", str(tmp_path / "run"))
    line = one_error_line(acg_process("plan", str(cfg), *out, *args, "--plain", cwd=tmp_path))
    assert named in line, line
    assert not (tmp_path / "run").exists() and not (tmp_path / "runs").exists()


def test_a_plugin_calling_sys_exit_at_import_is_isolated(monkeypatch):
    ep = md.EntryPoint("exits", "tests.reliability.exits_at_import", "acg")
    real = md.entry_points

    def entry_points(**kw):
        found = list(real(**kw))
        return [*found, ep] if kw.get("group") == "acg" else found

    monkeypatch.setattr(manager_module.md, "entry_points", entry_points)
    pm = PluginManager()
    failure = next(f for f in pm.failures if f.plugin == "exits")
    assert "SystemExit" in failure.error
    assert pm.components()  # the other plugins still load


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (("plan", "--bogus"), "acg plan: No such option: --bogus"),
        (("plan",), "acg plan: Missing argument 'config'"),
        (("report", "a", "b"), "acg report: Got unexpected extra argument(s) (b)"),
    ],
)
def test_usage_errors_are_the_documented_line(tmp_path, args, named):
    line = one_error_line(acg_process(*args, cwd=tmp_path))
    assert named in line and "--help" in line, line
