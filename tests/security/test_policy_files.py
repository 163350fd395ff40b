"""A policy zip or replay file from someone else's run directory runs no code (item 1 of
issue 12): a payload that would write a marker file when unpickled is never executed."""

from __future__ import annotations

import base64
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest
from acg_sb3 import DDPGLearner

from ..sb3.sb3_helpers import point_factory, spec
from ..sb3.test_transfer import FAST, make_prior


class _Payload:
    """Unpickling this calls ``open(marker, "w")``: the file appears iff pickle ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):  # type: ignore[no-untyped-def]
        return (open, (self.marker, "w"))


def _poison_zip(path: str, marker: Path) -> None:
    """Replace every ``:serialized:`` field of the zip's data record with the payload."""
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(members["data"])
    payload = base64.b64encode(pickle.dumps(_Payload(marker))).decode()
    for value in data.values():
        if isinstance(value, dict) and ":serialized:" in value:
            value[":serialized:"] = payload
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)


def test_a_pickle_payload_in_a_prior_zip_is_not_executed(tmp_path: Path) -> None:
    prior = make_prior(tmp_path)
    marker = tmp_path / "PWNED"
    _poison_zip(prior, marker)
    model = DDPGLearner(**FAST).build_model(
        spec(tmp_path, budget=100, prior=prior), point_factory()()
    )
    assert not marker.exists()
    assert model.learning_starts == 0  # it did transfer: spaces and weights were read


def test_a_pickle_payload_as_replay_buffer_is_refused_not_executed(tmp_path: Path) -> None:
    prior = make_prior(tmp_path, carry_replay_buffer=True)
    marker = tmp_path / "PWNED"
    Path(prior + ".replay.npz").write_bytes(pickle.dumps(_Payload(marker)))
    learner = DDPGLearner(**FAST, carry_replay_buffer=True)
    with pytest.raises(ValueError, match="replay buffer"):
        learner.build_model(spec(tmp_path, budget=100, prior=prior), point_factory()())
    assert not marker.exists()


def test_an_npz_holding_an_object_array_is_refused(tmp_path: Path) -> None:
    prior = make_prior(tmp_path, carry_replay_buffer=True)
    marker = tmp_path / "PWNED"
    with open(prior + ".replay.npz", "wb") as f:
        np.savez(f, observations=np.array([_Payload(marker)], dtype=object), pos=0, full=False)
    learner = DDPGLearner(**FAST, carry_replay_buffer=True)
    with pytest.raises(ValueError, match="replay buffer"):
        learner.build_model(spec(tmp_path, budget=100, prior=prior), point_factory()())
    assert not marker.exists()


def test_prior_with_other_spaces_is_named(tmp_path: Path) -> None:
    prior = make_prior(tmp_path)
    with zipfile.ZipFile(prior) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(members["data"])
    data["observation_space"]["_shape"] = [7]
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(prior, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)
    with pytest.raises(ValueError, match=r"observation space Box\(shape \(7,\)"):
        DDPGLearner(**FAST).build_model(spec(tmp_path, budget=100, prior=prior), point_factory()())
