"""Policies as bytes (what travels to and from a Ray worker), and attempt_timeout on the local
executors."""

from __future__ import annotations

import pytest

from acg_core.config.loader import parse_config
from acg_core.execution import ProcessExecutor, SerialExecutor
from acg_core.execution.ray.policy_files import PolicyFiles
from acg_core.session.run import run_method
from acg_core.testing.kit import toy_config


def test_a_policy_travels_with_its_companions_and_nothing_else(tmp_path):
    (tmp_path / "01-a-1234.zip").write_bytes(b"weights")
    (tmp_path / "01-a-1234.zip.replay.pkl").write_bytes(b"buffer")
    (tmp_path / "01-b-5678.zip").write_bytes(b"another policy")
    files = PolicyFiles.read(tmp_path / "01-a-1234.zip")
    assert files.name == "01-a-1234.zip"
    assert dict(files.files) == {"01-a-1234.zip": b"weights", "01-a-1234.zip.replay.pkl": b"buffer"}
    written = files.write(tmp_path / "elsewhere")
    assert written.read_bytes() == b"weights"
    assert (tmp_path / "elsewhere" / "01-a-1234.zip.replay.pkl").read_bytes() == b"buffer"


def test_an_attempt_s_checkpoints_come_back_with_its_policy(tmp_path):
    """A Ray worker sends back every file the attempt recorded beside its policy: checkpoints
    (``P.ckpt-<t>.toy.json``) do not extend the policy's name, and were left behind."""
    from acg_core.execution.ray.worker import policy_of
    from acg_core.files import FileDigest
    from acg_core.interfaces import Attempt
    from acg_core.task import Task

    folder = tmp_path / "policies"
    folder.mkdir()
    for name in ("00-t-k.toy.json", "00-t-k.ckpt-5.toy.json", "00-other.toy.json"):
        (folder / name).write_text(name)
    recorded = ("policies/00-t-k.toy.json", "policies/00-t-k.ckpt-5.toy.json")
    attempt = Attempt(
        "scratch", 0, Task.of([("x", 1.0)]), None, 10, 1, False, 10,
        policy="policies/00-t-k.toy.json",
        files=tuple(FileDigest(p, "0" * 64) for p in recorded),
    )  # fmt: skip
    _, files = policy_of(tmp_path, attempt)
    assert files is not None
    assert sorted(dict(files.files)) == ["00-t-k.ckpt-5.toy.json", "00-t-k.toy.json"]


def test_names_that_would_leave_the_folder_are_refused(tmp_path):
    for name in ("../evil", "/etc/evil", "a/../../evil"):
        with pytest.raises(ValueError, match="would leave its folder"):
            PolicyFiles(name, ((name, b"x"),)).write(tmp_path / "in")
    assert not (tmp_path / "evil").exists()


@pytest.mark.slow
@pytest.mark.parametrize("make", [SerialExecutor, lambda t: ProcessExecutor(2, t)])
def test_attempt_timeout_fails_the_run_naming_the_task(tmp_path, toy_manager, make):
    data = toy_config({"x": 0}, {"x": 1}, learner={"seconds_per_eval": 0.05})
    cfg = parse_config(data, path="t.toml")  # M_0 from scratch: 10 evaluations, 0.5 s
    with make(0.2) as executor:
        result = run_method(cfg, tmp_path, "plan", executor=executor, manager=toy_manager)
    assert result.status == "failed"
    assert result.error is not None
    assert result.error.startswith("attempt on 0 (iteration 0) raised: TimeoutError")
    assert "run.attempt_timeout = 0.2 s" in result.error
