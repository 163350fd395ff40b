"""The bad-input table (issue 12): configuration keys and values, command-line options and
files, each refused with exit code 2 and exactly one stderr line naming what is wrong, no
traceback, and nothing stored changed (a finished run and a finished study sit beside every
case and are compared byte for byte). Run in-process through the real ``acg`` group, so the
usage errors go through the same code as on a terminal."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.testing.kit import error_line

from .helpers import TOY

runner = CliRunner()
BASE = TOY  # the reliability toy's text, edited by each case

# (id, command line, edits of the toy config as (old, new), a fragment the line must hold)
# {cfg}: the edited config; {good}: the unedited one; {run}: a finished plan run directory;
# {study}: a finished study; {new}: a directory that must not be created; {tmp}: the folder
CONFIG = "plan {cfg} --out {new} --plain"
CASES: list[tuple[str, str, tuple[tuple[str, str], ...], str]] = [
    ("budget zero", CONFIG, (("budget = 1500", "budget = 0"),), "run.budget = 0"),
    ("budget negative", CONFIG, (("budget = 1500", "budget = -5"),), "run.budget = -5"),
    ("budget text", CONFIG, (("budget = 1500", 'budget = "many"'),), "run.budget = 'many'"),
    ("budget float", CONFIG, (("budget = 1500", "budget = 1500.5"),), "run.budget = 1500.5"),
    ("budget bool", CONFIG, (("budget = 1500", "budget = true"),), "run.budget = True"),
    ("threshold nan", CONFIG, (("threshold = 100.0", "threshold = nan"),), "run.threshold"),
    ("threshold text", CONFIG, (("threshold = 100.0", 'threshold = "x"'),), "run.threshold"),
    ("seed float", CONFIG, (("seed = 0", "seed = 0.5"),), "run.seed = 0.5"),
    ("workers zero", CONFIG, (("seed = 0", "seed = 0\nworkers = 0"),), "run.workers = 0"),
    ("unknown run key", CONFIG, (("seed = 0", "seed = 0\nbogus = 1"),), "bogus"),
    ("unknown section", CONFIG, (("[cost]", "[bogus]\nx = 1\n[cost]"),), "bogus"),
    ("scratch_tasks", CONFIG, (("seed = 0", 'seed = 0\nscratch_tasks = "some"'),), "some"),
    ("space.n one", CONFIG, (("n = 5", "n = 1"),), "space.n = 1"),
    ("space.n text", CONFIG, (("n = 5", 'n = "five"'),), "space.n = 'five'"),
    ("space.n huge", CONFIG, (("n = 5", "n = 100000"),), "space.n"),
    ("no target", CONFIG, (("target = { x = 2.0, y = 2.0 }", ""),), "space.target"),
    ("target not a table", CONFIG, (("target = { x = 2.0, y = 2.0 }", "target = 2"),), "target"),
    ("target value text", CONFIG, (("target = { x = 2.0", 'target = { x = "far"'),), "space"),
    ("target out of range", CONFIG, (("target = { x = 2.0", "target = { x = 20.0"),), "20"),
    ("target = initial", CONFIG, (("target = { x = 2.0", "target = { x = 0.0"),), "target.x"),
    (
        "unknown parameter",
        CONFIG,
        (
            ("{ x = 0.0, y = 0.0 }", "{ x = 0.0, q = 0.0 }"),
            ("{ x = 2.0, y = 2.0 }", "{ x = 2.0, q = 2.0 }"),
        ),
        "q",
    ),
    (
        "values repeat",
        CONFIG,
        (("n = 5", "n = { y = 5 }\nvalues = { x = [0.0, 1.0, 1.0, 2.0] }"),),
        "space.values.x",
    ),
    (
        "values closer than 1e-10",
        CONFIG,
        (("n = 5", "n = { y = 5 }\nvalues = { x = [0.0, 1.0, 1.00000000001, 2.0] }"),),
        "space.values.x = [0.0, 1.0, 1.00000000001, 2.0]",
    ),
    (
        "values one",
        CONFIG,
        (("n = 5", "n = { y = 5 }\nvalues = { x = [0.0] }"),),
        "space.values.x = [0.0]",
    ),
    (
        "values nan",
        CONFIG,
        (("n = 5", "n = { y = 5 }\nvalues = { x = [0.0, nan, 2.0] }"),),
        "space.values.x",
    ),
    ("distance", CONFIG, (("n = 5", 'n = 5\ndistance = "taxi"'),), "space.distance = 'taxi'"),
    (
        "parametriser",
        CONFIG,
        (('[parametriser]\nname = "toy"', '[parametriser]\nname = "nope"'),),
        "nope",
    ),
    ("simulator", CONFIG, (('[simulator]\nname = "toy"', '[simulator]\nname = "nope"'),), "nope"),
    ("learner", CONFIG, (('[learner]\nname = "toy"', '[learner]\nname = "nope"'),), "nope"),
    ("cost", CONFIG, (('name = "linear"', 'name = "nope"'),), "nope"),
    ("learner noise", CONFIG, (("noise = 0.2", "noise = 2"),), "noise = 2"),
    ("learner option", CONFIG, (("noise = 0.2", "noise = 0.2\nbogus = 1"),), "bogus"),
    ("learner eval_every", CONFIG, (("noise = 0.2", "noise = 0.2\neval_every = 0"),), "eval_every"),
    (
        "parametriser low/high",
        CONFIG,
        (('[parametriser]\nname = "toy"', '[parametriser]\nname = "toy"\nlow = 5\nhigh = 1'),),
        "low = 5",
    ),
    ("TOML syntax", CONFIG, (("[space]", "[space"),), "not valid TOML"),
    ("config missing", "plan {tmp}/nope.toml --out {new}", (), "no such file"),
    ("config a directory", "plan {tmp} --out {new}", (), "is a directory"),
    ("config not text", "plan {binary} --out {new}", (), "binary.toml"),
    ("--workers 0", "plan {good} --out {new} --workers 0", (), "--workers = 0"),
    ("--workers 257", "plan {good} --out {new} --workers 257", (), "--workers = 257"),
    ("--seed text", "plan {good} --out {new} --seed abc", (), "--seed"),
    ("unknown option", "plan {good} --out {new} --bogus", (), "No such option: --bogus"),
    ("missing argument", "plan", (), "Missing argument 'config'"),
    ("unknown command", "bogus", (), "No such command 'bogus'"),
    ("baseline kind", "baseline nope {good} --out {new}", (), "'nope'"),
    ("--scratch-tasks", "baseline scratch {good} --out {new} --scratch-tasks some", (), "some"),
    ("--out empty", "plan {good} --out=", (), "--out = ''"),
    ("--out under a file", "plan {good} --out {tmp}/afile/run", (), "afile"),
    ("rerun without --resume", "plan {good} --out {run}", (), "--resume"),
    (
        "resume another config",
        CONFIG.replace("{new}", "{run}") + " --resume",
        (("budget = 1500", "budget = 1400"),),
        "different configuration",
    ),
    (
        "second run method",
        "baseline direct {cfg} --out {run} --resume",
        (("budget = 1500", "budget = 1400"),),
        "different configuration",
    ),
    ("report --format", "report {run} --format pdf", (), "--format = 'pdf'"),
    ("report not a run", "report {tmp}/empty", (), "not a run directory"),
    ("report missing", "report {tmp}/nope", (), "nope"),
    ("study --seeds 0", "study {good} --seeds 0 --out {new}", (), "--seeds = 0"),
    ("study --methods", "study {good} --methods plan,bogus --out {new}", (), "plan,bogus"),
    ("study --workers", "study {good} --workers 0 --out {new}", (), "--workers = 0"),
    ("study rerun", "study {good} --seeds 1 --out {study}", (), "--resume"),
    (
        "study other config",
        "study {cfg} --seeds 1 --out {study} --resume",
        (("budget = 1500", "budget = 1400"),),
        "different configuration",
    ),
    ("plugins check --budget 0", "plugins check toy --budget 0", (), "--budget = 0"),
    ("plugins check unknown", "plugins check nope", (), "'nope'"),
    ("plugins check --kind", "plugins check toy --kind bogus", (), "'bogus'"),
    ("config check", "config check {cfg}", (("budget = 1500", "budget = 0"),), "run.budget = 0"),
    ("train --seeds 0", "train {run}/curriculum.json --seeds 0 --out {new}", (), "--seeds = 0"),
    ("train not a curriculum", "train {good} --out {new}", (), "toy.toml"),
    ("render missing", "render {tmp}/nope --out {new}/a.gif", (), "nope"),
    ("render not a run", "render {tmp}/empty --out {new}/a.gif", (), "not a run directory"),
    ("render --out suffix", "render {run} --out {new}/a.webm", (), "--out = "),
    ("render --task", "render {run} --task 9-9 --out {new}/a.gif", (), "--task = '9-9'"),
    ("render --method", "render {run} --method bogus --out {new}/a.gif", (), "'bogus'"),
    ("render unrun method", "render {run} --method scratch --out {new}/a.gif", (), "scratch"),
    ("render --episodes 0", "render {run} --episodes 0 --out {new}/a.gif", (), "--episodes"),
    ("render --seed", "render {study} --seed 7 --out {new}/a.gif", (), "--seed = 7"),
    # issue 24: bounds on every count, seed and growth factor
    (
        "budget_growth 1e308",
        CONFIG,
        (("seed = 0", "seed = 0\nbudget_growth = 1e308"),),
        "run.budget_growth = 1e+308",
    ),
    ("seed past 2**32", CONFIG, (("seed = 0", "seed = 4294967296"),), "run.seed = 4294967296"),
    ("--seed past 2**32", "plan {good} --out {new} --seed 4294967296", (), "--seed = 4294967296"),
    ("study --seeds 1e11", "study {good} --seeds 100000000000 --out {new}", (), "--seeds = 1000"),
    (
        "train --seeds 1e11",
        "train {run}/curriculum.json --seeds 100000000000 --out {new}",
        (),
        "--seeds = 100000000000",
    ),
    ("render --max-frames", "render {run} --max-frames 1000000000 --out {new}/a.gif", (), "--max"),
]


def _snapshot(*folders: Path) -> dict[str, str]:
    """Every file under ``folders`` (but the lock file) → its SHA-256."""
    return {
        str(p): hashlib.sha256(p.read_bytes()).hexdigest()
        for folder in folders
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != ".acg-lock"
    }


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> tuple[Path, Path, Path]:
    """The unedited config, a finished plan run and a finished one-seed study made with it."""
    folder = tmp_path_factory.mktemp("finished")
    good = folder / "toy.toml"
    good.write_text(BASE)
    for args in (
        ["plan", str(good), "--out", str(folder / "run")],
        ["study", str(good), "--seeds", "1", "--out", str(folder / "study")],
    ):
        res = runner.invoke(app, [*args, "--plain"])
        assert res.exit_code == 0, res.output
    return good, folder / "run", folder / "study"


@pytest.mark.parametrize(
    ("args", "edits", "named"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_bad_input_exits_2_with_one_line_and_changes_nothing(
    tmp_path, monkeypatch, finished, args, edits, named
):
    good, run, study = finished
    monkeypatch.chdir(tmp_path)
    text = BASE
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    (tmp_path / "cfg.toml").write_text(text)
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00[run]\x00")
    (tmp_path / "afile").write_text("")
    (tmp_path / "empty").mkdir()
    paths = dict(
        cfg=tmp_path / "cfg.toml",
        good=good,
        run=run,
        study=study,
        new=tmp_path / "new",
        tmp=tmp_path,
        binary=tmp_path / "binary.toml",
    )
    before = _snapshot(run, study)
    line = error_line(runner.invoke(app, [a.format(**paths) for a in args.split(" ")]))
    assert named in line, line
    assert _snapshot(run, study) == before
    assert not (tmp_path / "new").exists() and not (tmp_path / "runs").exists()


def test_the_table_has_at_least_40_cases():
    assert len(CASES) >= 40
