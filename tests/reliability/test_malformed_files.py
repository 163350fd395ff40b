"""Malformed files give the one documented line, never a traceback (issue 24, finding 6): JSON
and TOML nested deeper than the parsers go, result files whose records are not JSON objects,
and policy files the learner refuses (a toy policy of the wrong shape, batched ``.npz`` files
with foreign members or broken headers, an SB3 zip whose ``.pth`` would need pickle), each with
its checksum forged in the store so that the file itself is what is judged. ``acg report
--format html`` leaves out the GIF it cannot make, says why, and writes the rest."""

from __future__ import annotations

import hashlib
import io
import json
import shutil
import sqlite3
import zipfile
from pathlib import Path

import numpy as np
import pytest

from acg_core.testing.kit import acg, error_line, write_config

from .helpers import write_toy

DEEP_JSON = "[" * 100_000 + "]" * 100_000


def forge(run: Path, name: str) -> None:
    """Record the current SHA-256 of the run's files whose path holds ``name``, as someone who
    also edits the store would: the file's content is then what is refused, not its digest."""
    with sqlite3.connect(run / "run.sqlite") as db:
        for key, files in db.execute("SELECT key, files FROM attempts").fetchall():
            digests = json.loads(files or "[]")
            for entry in digests:
                if name in entry[0]:
                    entry[1] = hashlib.sha256((run / entry[0]).read_bytes()).hexdigest()
            db.execute("UPDATE attempts SET files = ? WHERE key = ?", (json.dumps(digests), key))


def final_policy(run: Path) -> Path:
    """The policy file of the run's final curriculum step (what ``acg render`` shows)."""
    return run / json.loads((run / "curriculum.json").read_text())["curriculum"][-1]["policy"]


@pytest.fixture(scope="module")
def toy(tmp_path_factory) -> tuple[Path, Path, Path]:
    """The reliability toy's config, a finished plan run and a finished one-seed study."""
    folder = tmp_path_factory.mktemp("malformed")
    config = write_toy(folder)
    for args in (
        ("plan", "--out", folder / "run"),
        ("study", "--seeds", "1", "--out", folder / "study"),
    ):
        res = acg(args[0], config, *args[1:], "--plain")
        assert res.exit_code == 0, res.output
    return config, folder / "run", folder / "study"


def _copy(source: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(source, tmp_path / source.name))


def test_a_deeply_nested_toml_config_is_one_line(tmp_path):
    config = write_toy(tmp_path)
    config.write_text(config.read_text() + "\n[study]\ndeep = " + "[" * 5000 + "]" * 5000 + "\n")
    line = error_line(acg("config", "check", config))
    assert str(config) in line and "nested too deeply" in line, line


def test_a_deeply_nested_curriculum_json_is_one_line_for_train(tmp_path):
    path = tmp_path / "curriculum.json"
    path.write_text(DEEP_JSON)
    line = error_line(acg("train", path, "--out", tmp_path / "new"))
    assert str(path) in line and "nested too deeply" in line, line


def _edit_json(path: Path, where: tuple, value: object) -> None:
    """Put ``value`` at ``where`` (keys and indices) in the JSON file ``path``; ``()``: the
    whole file."""
    if not where:
        path.write_text(json.dumps(value))
        return
    data = json.loads(path.read_text())
    node = data
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = value
    path.write_text(json.dumps(data))


@pytest.mark.parametrize(
    ("where", "value", "named"),
    [
        ((), DEEP_JSON, "nested too deeply"),
        (("runs", 0, "methods", "plan"), [1, 2], "must be a JSON object, not a list"),
        (("runs", 0, "methods", "scratch"), 7, "must be a JSON object, not a number"),
        (("totals",), [1], "totals must be a JSON object, not a list"),
    ],
    ids=["deep", "a method a list", "a method a number", "totals a list"],
)
def test_a_study_json_record_that_is_no_object_is_one_line_for_report(
    tmp_path, toy, where, value, named
):
    study = _copy(toy[2], tmp_path)
    if where:
        _edit_json(study / "study.json", where, value)
    else:
        (study / "study.json").write_text(str(value))
    line = error_line(acg("report", study))
    assert "study.json" in line and named in line, line


def test_a_curriculum_json_that_is_a_list_is_one_line_for_report(tmp_path, toy):
    run = _copy(toy[1], tmp_path)
    _edit_json(run / "curriculum.json", (), [1, 2])
    line = error_line(acg("report", run))
    assert "curriculum.json" in line and "must be a JSON object, not a list" in line, line


@pytest.mark.parametrize("value", [[1, 2], 7], ids=["a list", "a number"])
def test_a_curriculum_iteration_that_is_no_object_is_one_line(tmp_path, toy, value):
    run = _copy(toy[1], tmp_path)
    _edit_json(run / "curriculum.json", ("iterations", 0), value)
    for args in (("report", run), ("train", run / "curriculum.json", "--out", tmp_path / "new")):
        line = error_line(acg(*args))
        assert "curriculum.json" in line and "must be a JSON object" in line, line


def test_a_train_json_that_is_no_object_is_one_line_for_report(tmp_path):
    folder = tmp_path / "train"
    folder.mkdir()
    (folder / "train.json").write_text("[1, 2]")
    line = error_line(acg("report", folder))
    assert "train.json" in line and "not a list" in line, line


@pytest.mark.parametrize(
    "content",
    ["[1, 2]", '{"task": [1, 2]}', '{"learner": "toy"}', DEEP_JSON],
    ids=["a list", "task a list", "no task", "deep"],
)
def test_a_toy_policy_of_the_wrong_shape_is_one_line_for_render(tmp_path, toy, content):
    run = _copy(toy[1], tmp_path)
    policy = final_policy(run)
    policy.write_text(content)
    forge(run, policy.name)
    line = error_line(acg("render", run, "--out", tmp_path / "new" / "a.gif"))
    assert policy.name in line and "toy policy" in line, line
    assert not (tmp_path / "new").exists()


# -- batched .npz policies ------------------------------------------------------------------------
def _npy(array: np.ndarray) -> bytes:
    out = io.BytesIO()
    np.save(out, array)
    return out.getvalue()


def _rewrite_npz(path: Path, case: str) -> None:
    """Rewrite a batched policy file as one malformed ``case``."""
    with zipfile.ZipFile(path) as archive:
        members = {i.filename: archive.read(i.filename) for i in archive.infolist()}
    raw = np.load(io.BytesIO(members["__header__.npy"]))
    header = json.loads(raw.tobytes().decode())
    if case == "extra member":
        members["bomb.npy"] = _npy(np.zeros(4_000_000, np.uint8))
    elif case == "member too large":
        members[".actor[0][0].npy"] = _npy(np.zeros(65 * 2**20 + 1, np.uint8))
    elif case == "header a list":
        members["__header__.npy"] = _npy(np.frombuffer(b"[1, 2]", np.uint8))
    elif case == "header without obs_dim":
        del header["obs_dim"]
        members["__header__.npy"] = _npy(np.frombuffer(json.dumps(header).encode(), np.uint8))
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)


@pytest.fixture(scope="module")
def batched(tmp_path_factory) -> Path:
    pytest.importorskip("jax")
    folder = tmp_path_factory.mktemp("batched")
    config = write_config(folder, "tiny-batched")
    res = acg("plan", config, "--out", folder / "run", "--plain")
    assert res.exit_code == 0, res.output
    return folder / "run"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("case", "named"),
    [
        ("extra member", "'bomb.npy' is not one of the format's arrays"),
        ("member too large", "declares"),
        ("header a list", "the header is not a JSON object"),
        ("header without obs_dim", "KeyError: 'obs_dim'"),
    ],
)
def test_a_malformed_batched_policy_is_one_line_for_render(tmp_path, batched, case, named):
    run = _copy(batched, tmp_path)
    policy = final_policy(run)
    _rewrite_npz(policy, case)
    forge(run, policy.name)
    line = error_line(acg("render", run, "--out", tmp_path / "new" / "a.gif"))
    assert policy.name in line and named in line, line


# -- SB3 zips ------------------------------------------------------------------------------------
class _Payload:
    """Unpickling this calls ``open(marker, "w")``: the file appears iff pickle ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):  # type: ignore[no-untyped-def]
        return (open, (self.marker, "w"))


@pytest.fixture(scope="module")
def pendulum(tmp_path_factory) -> Path:
    pytest.importorskip("stable_baselines3")
    folder = tmp_path_factory.mktemp("sb3")
    config = write_config(folder, "tiny-pendulum")
    res = acg("plan", config, "--out", folder / "run", "--plain")
    assert res.exit_code == 0, res.output
    return folder / "run"


@pytest.mark.slow
def test_a_refused_sb3_pth_is_one_line_for_render_and_a_note_in_the_html_report(tmp_path, pendulum):
    import torch

    run = _copy(pendulum, tmp_path)
    policy = final_policy(run)
    marker = tmp_path / "PWNED"
    with zipfile.ZipFile(policy) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    payload = io.BytesIO()
    torch.save({"weight": _Payload(marker)}, payload)
    members["policy.pth"] = payload.getvalue()
    with zipfile.ZipFile(policy, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    forge(run, policy.name)
    line = error_line(acg("render", run, "--out", tmp_path / "new" / "a.gif"))
    assert policy.name in line and "refused" in line and "pickle" in line, line
    res = acg("report", run, "--format", "html")
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output
    html = (run / "report" / "report.html").read_text()
    assert "No GIF" in html and policy.name in html
    assert not marker.exists()
