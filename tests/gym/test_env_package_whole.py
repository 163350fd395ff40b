"""Issue 22's "done when": one env package of a researcher's own through everything at once.

:mod:`acg_testenvs.goal` (``acg_testenvs/Goal-v0``: a ``Dict`` observation, an ``int`` make
keyword ``size``, a nested float attribute ``task.goal``, ``rgb_array`` frames) reached only
through ``imports``, wrapped by the package's own wrappers, learned by PPO with
``MultiInputPolicy``, ``n_envs = 2`` and ``normalize = true`` in the process pool
(``workers = 2``), the target reached by a transfer, then ``acg render`` of the run: one real
``acg plan`` and one real ``acg render``, both subprocesses with ``tests/gym`` on
``PYTHONPATH`` (so the spawned workers import the package themselves).

The threshold (-100) is below any return the env can give (10 steps of at most
``goal + size / 2`` = 3 m), so every attempt solves at its first evaluation: what is checked is
what reaches the env, the learner and the files, not what is learned.
"""

from __future__ import annotations

import base64
import json
import re
import zipfile
from pathlib import Path

import imageio.v3 as iio
import pytest

from acg_core.testing.kit import config, to_toml

from .packages import package_acg

ENV_ID = "acg_testenvs/Goal-v0"
PARAMETERS = {
    "size": {"set": "kwarg", "type": "int", "default": 4, "low": 2, "high": 6, "unit": "m"},
    "goal": {
        "set": "attribute",
        "path": "task.goal",
        "default": 0.5,
        "low": 0.1,
        "high": 2.0,
        "unit": "m",
    },
}
LEARNER = {"n_envs": 2, "normalize": True, "evaluate_prior": False}


def _config(records: Path, marks: Path) -> dict:
    data = config(
        "tiny-gymnasium",
        run={"threshold": -100.0, "workers": 2},
        parametriser={
            "env_id": ENV_ID,
            "imports": ["acg_testenvs.goal"],
            "wrappers": [
                {"acg_testenvs.wrappers.Mark": {"folder": str(marks)}},
                {"acg_testenvs.goal.Record": {"folder": str(records)}},
                "acg_testenvs.wrappers.Tag",
            ],
            "parameters": PARAMETERS,
        },
        learner=LEARNER,
    )
    data["space"] = {
        "initial": {"size": 2, "goal": 0.2},
        "target": {"size": 4, "goal": 1.0},
        "n": {"size": 2, "goal": 2},
    }
    return data


def _zip_data(policy: Path) -> tuple[dict, list[str]]:
    with zipfile.ZipFile(policy) as z:
        return json.loads(z.read("data")), z.namelist()


def _count(policy: Path) -> float:
    with zipfile.ZipFile(policy) as z:
        stats = json.loads(z.read("acg_vecnormalize.json"))
    return float(stats["obs_rms"]["observation"]["count"])


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_one_env_package_through_plan_and_render(tmp_path: Path) -> None:
    records, marks, run = tmp_path / "records", tmp_path / "marks", tmp_path / "run"
    records.mkdir()
    marks.mkdir()
    path = tmp_path / "acg.toml"
    path.write_text(to_toml(_config(records, marks)))
    package_acg("plan", path, "--out", run, "--plain")

    # the curriculum: the initial task solved, the target reached by a transfer from a prior
    result = json.loads((run / "curriculum.json").read_text())
    assert result["status"] == "solved", result
    steps = result["curriculum"]
    assert [s["label"] for s in steps] == ["2-0.2", "4-1"], steps
    (transfer,) = [i for i in result["iterations"] if i["chosen_label"] == "4-1"]
    assert transfer["prior_label"] == "2-0.2", transfer
    assert any(a["label"] == "4-1" and a["solved"] for a in transfer["attempts"]), transfer

    # the envs: made in the pool's spawned workers, each given an int size and the float goal
    assert any(m.name.startswith("SpawnProcess") for m in marks.iterdir()), list(marks.iterdir())
    got = [json.loads(p.read_text()) for p in records.iterdir()]
    assert {(g["size"], g["size_type"]) for g in got} >= {(2, "int"), (4, "int")}, got
    assert {g["goal"] for g in got} >= {0.2, 1.0}, got

    # the learner: MultiInputPolicy, two envs, the normalisation inside every policy zip,
    # carried to the transfer and updated there
    policies = sorted(run.glob("policies/*/*.zip"))
    assert len(policies) >= 2, policies
    for policy in policies:
        data, members = _zip_data(policy)
        assert "acg_vecnormalize.json" in members, (policy, members)
        # the class as SB3 pickled it (a reference: module, then name), read without unpickling
        pickled = base64.b64decode(data["policy_class"][":serialized:"])
        assert b"stable_baselines3.common.policies" in pickled, pickled
        assert b"MultiInputActorCriticPolicy" in pickled, pickled
        assert data["n_envs"] == 2, policy
    initial, target = (run / s["policy"] for s in steps)
    assert _count(target) > _count(initial)

    # acg render of the run: the target's final policy rolled out into a real GIF
    gif = tmp_path / "goal.gif"
    res = package_acg("render", run, "--out", gif)
    assert f"wrote {gif}" in res.stdout, res.stdout
    frames = iio.imread(gif.read_bytes(), index=None, extension=".gif")
    assert frames.ndim == 4 and frames.shape[1:] == (16, 64, 3), frames.shape
    written = int(re.search(r": (\d+) frames at", res.stdout).group(1))  # type: ignore[union-attr]
    assert frames.shape[0] == written == 11, res.stdout  # reset and the episode's 10 steps
    assert (frames[..., 1] == 255).any(axis=(1, 2)).all()  # the goal drawn in every frame
