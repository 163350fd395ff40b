"""Writes never leave an acg directory (finding 1 of issue 24).

Someone else's run, study or train directory may hold symbolic links planted where acg writes:
the lock, the write probe, the ``*.json.tmp`` files, a pending attempt's (predictable) policy
file, the report's and render's files, the ``report/`` and ``render/`` folders themselves, a
``seed-<s>`` folder, ``run.sqlite``. Each test plants such links pointing at *victims* outside
the directory, runs the command, and checks that no victim changed (bytes, mtime) and that
nothing appeared outside: a planted file link is replaced or removed, a planted folder link or
store link is refused with one ``acg: error:`` line.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from acg_core.errors import StoreError
from acg_core.execution.ray.policy_files import PolicyFiles
from acg_core.files import clear_way, make_folder, write_file
from acg_core.storage.directory import RunDirectory
from acg_core.task import Task
from acg_core.testing.kit import Project


class Outside:
    """A folder outside every acg directory: victim files and folders, and a snapshot of
    everything in it (bytes and mtime of each file, the names in each folder)."""

    def __init__(self, root: Path) -> None:
        self.root = root
        root.mkdir()
        self._n = 0
        self._before: dict[str, object] = {}

    def victim(self, content: str = "precious\n") -> Path:
        self._n += 1
        path = self.root / f"victim-{self._n}"
        path.write_text(content)
        return path

    def folder(self) -> Path:
        self._n += 1
        path = self.root / f"victim-folder-{self._n}"
        path.mkdir()
        (path / "keep").write_text("keep\n")
        return path

    def plant(self, at: Path, target: Path | None = None) -> Path:
        """A link at ``at`` to a new victim file (or to ``target``)."""
        at.parent.mkdir(parents=True, exist_ok=True)
        victim = target if target is not None else self.victim()
        at.symlink_to(victim)
        return victim

    def snapshot(self) -> dict[str, object]:
        seen: dict[str, object] = {}
        for folder, dirs, files in os.walk(self.root):
            rel = os.path.relpath(folder, self.root)
            seen[rel + "/"] = sorted(dirs + files)
            for name in files:
                path = Path(folder) / name
                st = path.lstat()
                seen[f"{rel}/{name}"] = (path.read_bytes(), st.st_mtime_ns, st.st_size)
        return seen

    def freeze(self) -> None:
        self._before = self.snapshot()

    def assert_unchanged(self) -> None:
        assert self.snapshot() == self._before


def _refused(done: object, *words: str) -> None:
    output = done.output  # type: ignore[attr-defined]
    assert done.exit_code == 2, output  # type: ignore[attr-defined]
    lines = [line for line in output.splitlines() if line.strip()]
    assert lines[-1].startswith("acg: error:"), output
    assert "Traceback" not in output
    for word in words:
        assert word in lines[-1], output


def _ok(done: object) -> None:
    assert done.exit_code == 0, done.output  # type: ignore[attr-defined]


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished toy plan and scratch baseline: the names of the policy files a fresh run of
    the same configuration will write (attempt keys do not depend on the directory)."""
    folder = tmp_path_factory.mktemp("reference")
    project = Project(folder, "toy")
    _ok(project.acg("plan", "CONFIG", "--out", "r"))
    _ok(project.acg("baseline", "scratch", "CONFIG", "--out", "r"))
    return folder / "r"


def _policy_names(reference: Path, method: str) -> list[str]:
    return sorted(p.name for p in (reference / "policies" / method).iterdir())


@pytest.mark.slow
def test_plan_into_a_prepared_out_writes_through_no_planted_link(
    tmp_path: Path, reference: Path
) -> None:
    outside = Outside(tmp_path / "outside")
    project = Project(tmp_path / "p", "toy")
    out = project.path("r")
    for name in (".acg-write-test", "curriculum.json.tmp", "curriculum.json"):
        outside.plant(out / name)
    for name in _policy_names(reference, "plan"):
        outside.plant(out / "policies" / "plan" / name)
    outside.freeze()
    _ok(project.acg("plan", "CONFIG", "--out", "r"))
    outside.assert_unchanged()
    assert not (out / "curriculum.json").is_symlink()
    assert json.loads((out / "curriculum.json").read_text())["status"] == "solved"
    assert not any(p.is_symlink() for p in (out / "policies" / "plan").iterdir())


@pytest.mark.slow
def test_a_resumed_baseline_writes_its_pending_policies_in_the_directory(
    tmp_path: Path, reference: Path
) -> None:
    outside = Outside(tmp_path / "outside")
    project = Project(tmp_path / "p", "toy")
    _ok(project.acg("plan", "CONFIG", "--out", "r"))
    out = project.path("r")
    for name in _policy_names(reference, "scratch"):
        outside.plant(out / "policies" / "scratch" / name)
    for name in (".acg-write-test", "scratch.json.tmp", "scratch.json"):
        outside.plant(out / name)
    outside.freeze()
    _ok(project.acg("baseline", "scratch", "CONFIG", "--out", "r"))
    _ok(project.acg("plan", "CONFIG", "--out", "r", "--resume"))
    outside.assert_unchanged()
    assert not any(p.is_symlink() for p in (out / "policies" / "scratch").iterdir())


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["link", "directory", "fifo"])
def test_a_lock_that_is_not_a_regular_file_is_refused(tmp_path: Path, kind: str) -> None:
    outside = Outside(tmp_path / "outside")
    project = Project(tmp_path / "p", "toy")
    _ok(project.acg("plan", "CONFIG", "--out", "r"))
    lock = project.path("r", ".acg-lock")
    lock.unlink(missing_ok=True)
    if kind == "link":
        outside.plant(lock)
    elif kind == "directory":
        lock.mkdir()
    else:
        os.mkfifo(lock)
    outside.freeze()
    _refused(project.acg("plan", "CONFIG", "--out", "r", "--resume"), ".acg-lock")
    outside.assert_unchanged()


@pytest.mark.slow
def test_a_linked_store_is_refused_and_the_other_store_untouched(
    tmp_path: Path, reference: Path
) -> None:
    outside = Outside(tmp_path / "outside")
    other = outside.root / "other.sqlite"
    shutil.copyfile(reference / "run.sqlite", other)
    project = Project(tmp_path / "p", "toy")
    outside.plant(project.path("r", "run.sqlite"), other)
    outside.freeze()
    _refused(project.acg("plan", "CONFIG", "--out", "r", "--resume"), "run.sqlite")
    _refused(project.acg("report", "r"), "run.sqlite")
    outside.assert_unchanged()


@pytest.mark.slow
def test_report_replaces_planted_file_links_and_refuses_a_linked_folder(
    tmp_path: Path, reference: Path
) -> None:
    outside = Outside(tmp_path / "outside")
    project = Project(tmp_path / "p", "toy")
    _ok(project.acg("plan", "CONFIG", "--out", "r"))
    _ok(project.acg("report", "r", "--out", "first"))
    names = sorted(p.name for p in project.path("first").iterdir())
    for name in [*names, "report.html"]:
        outside.plant(project.path("r", "report", name))
    shutil.copytree(project.path("r"), project.path("r2"), symlinks=True)
    shutil.rmtree(project.path("r2", "report"))
    victim_folder = outside.folder()
    outside.plant(project.path("r2", "report"), victim_folder)
    outside.freeze()
    _ok(project.acg("report", "r"))
    _refused(project.acg("report", "r2"), "report")
    outside.assert_unchanged()
    assert not any(project.path("r", "report", name).is_symlink() for name in names)
    _ok(project.acg("report", "r", "--format", "html"))  # a link at report.html: replaced
    outside.assert_unchanged()


@pytest.mark.slow
def test_render_replaces_planted_file_links_and_refuses_a_linked_folder(tmp_path: Path) -> None:
    outside = Outside(tmp_path / "outside")
    project = Project(tmp_path / "p", "toy")
    _ok(project.acg("plan", "CONFIG", "--out", "r"))
    shutil.copytree(project.path("r"), project.path("r2"), symlinks=True)
    for name in ("plan-4-4.gif.tmp", "plan-4-4.gif"):
        outside.plant(project.path("r", "render", name))
    outside.plant(project.path("r2", "render"), outside.folder())
    outside.freeze()
    _ok(project.acg("render", "r"))
    _refused(project.acg("render", "r2"), "render")
    outside.assert_unchanged()
    assert project.path("r", "render", "plan-4-4.gif").read_bytes()[:3] == b"GIF"


@pytest.mark.slow
def test_study_resume_writes_through_no_planted_link(tmp_path: Path) -> None:
    outside = Outside(tmp_path / "outside")
    project = Project(tmp_path / "p", "toy-study")
    _ok(project.acg("study", "CONFIG", "--seeds", "1", "--out", "s", "--plain"))
    study = project.path("s")
    seed = next(study.glob("seed-*"))
    for path in (
        study / ".acg-write-test",
        study / "study.json.tmp",
        seed / ".acg-write-test",
        seed / "curriculum.json.tmp",
        seed / "scratch.json.tmp",
        seed / "direct.json.tmp",
    ):
        outside.plant(path)
    outside.freeze()
    _ok(project.acg("study", "CONFIG", "--seeds", "1", "--out", "s", "--resume", "--plain"))
    outside.assert_unchanged()
    # a second seed's folder planted as a link to a folder outside: refused, not followed
    seed_of = int(seed.name.removeprefix("seed-"))
    outside.plant(study / f"seed-{seed_of + 1}", outside.folder())
    outside.freeze()
    _refused(
        project.acg("study", "CONFIG", "--seeds", "2", "--out", "s", "--resume", "--plain"),
        f"seed-{seed_of + 1}",
    )
    outside.assert_unchanged()


@pytest.mark.slow
def test_train_into_a_prepared_out_writes_through_no_planted_link(tmp_path: Path) -> None:
    outside = Outside(tmp_path / "outside")
    project = Project(tmp_path / "p", "toy")
    _ok(project.acg("plan", "CONFIG", "--out", "r"))
    out = project.path("t")
    for name in ("train.json.tmp", ".acg-write-test"):
        outside.plant(out / name)
    for name in ("train.csv", "report.json"):
        outside.plant(out / "report" / name)
    outside.freeze()
    args = ("train", "r/curriculum.json", "--seeds", "1", "--out", "t")
    _ok(project.acg(*args))
    _ok(project.acg("report", "t"))
    outside.assert_unchanged()
    outside.plant(project.path("t2", "seed-100"), outside.folder())
    outside.freeze()
    _refused(project.acg("train", "r/curriculum.json", "--seeds", "1", "--out", "t2"), "seed-100")
    outside.assert_unchanged()


# -- the primitives, one planted link each ------------------------------------------------------
def test_an_atomic_write_replaces_a_planted_link_and_leaves_no_temporary(tmp_path: Path) -> None:
    outside = Outside(tmp_path / "outside")
    out = tmp_path / "run"
    victim = outside.plant(out / "curriculum.json")
    outside.freeze()
    write_file(out / "curriculum.json", "{}\n", follow_folder=True)
    outside.assert_unchanged()
    assert victim.read_text() == "precious\n"
    assert sorted(p.name for p in out.iterdir()) == ["curriculum.json"]
    assert not (out / "curriculum.json").is_symlink()


def test_a_linked_folder_is_refused_at_every_depth(tmp_path: Path) -> None:
    outside = Outside(tmp_path / "outside")
    out = tmp_path / "run"
    outside.plant(out / "policies", outside.folder())
    outside.freeze()
    with pytest.raises(StoreError, match="policies: a symbolic link"):
        make_folder(out, "policies/plan")
    with pytest.raises(StoreError, match="a symbolic link"):
        write_file(out / "policies" / "x.zip", b"data")
    with pytest.raises(StoreError, match="a symbolic link"):
        RunDirectory(out).policy_path("plan", 1, Task.of({"x": 1.0}), "0" * 16)
    outside.assert_unchanged()


def test_the_way_is_cleared_for_a_pending_policy(tmp_path: Path) -> None:
    outside = Outside(tmp_path / "outside")
    folder = make_folder(tmp_path / "run", "policies/plan")
    for name in ("01-a-1234abcd.zip", "01-a-1234abcd.zip.replay.npz", "01-a-1234abcd.toy.json"):
        outside.plant(folder / name)
    (folder / "01-a-1234abcd.stale").write_text("a try that was killed")
    (folder / "02-b-00000000.zip").write_text("another attempt's policy")
    outside.freeze()
    clear_way(folder, "01-a-1234abcd")
    outside.assert_unchanged()
    assert sorted(p.name for p in folder.iterdir()) == ["02-b-00000000.zip"]
    (folder / "01-a-1234abcd.d").mkdir()
    with pytest.raises(StoreError, match="a directory where a pending attempt's policy"):
        clear_way(folder, "01-a-1234abcd")


def test_a_linked_log_folder_is_refused(tmp_path: Path) -> None:
    outside = Outside(tmp_path / "outside")
    out = tmp_path / "run"
    out.mkdir()
    outside.plant(out / "tensorboard", outside.folder())
    outside.freeze()
    with pytest.raises(StoreError, match="tensorboard: a symbolic link"):
        RunDirectory(out).log_dir("plan", 1, Task.of({"x": 1.0}), 7)
    outside.assert_unchanged()


def test_policy_bytes_from_a_worker_never_go_through_a_planted_link(tmp_path: Path) -> None:
    """The Ray driver writes a worker's policy files into the run directory."""
    outside = Outside(tmp_path / "outside")
    folder = make_folder(tmp_path / "run", "policies/plan")
    outside.plant(folder / "p.zip")
    outside.plant(folder / "p.zip.replay.npz")
    outside.freeze()
    files = PolicyFiles("p.zip", (("p.zip", b"zip"), ("p.zip.replay.npz", b"npz")))
    assert files.write(folder) == folder / "p.zip"
    outside.assert_unchanged()
    assert (folder / "p.zip").read_bytes() == b"zip"
    assert not (folder / "p.zip").is_symlink()
    outside.plant(tmp_path / "run2" / "policies" / "plan", outside.folder())
    outside.freeze()
    with pytest.raises(StoreError, match="a symbolic link"):
        files.write(tmp_path / "run2" / "policies" / "plan")
    outside.assert_unchanged()
