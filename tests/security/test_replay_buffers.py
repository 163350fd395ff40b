"""A replay buffer beside an SB3 prior is loaded only when the prior vouches for it (issue 24,
finding 7): the policy zip, whose own SHA-256 the run store checks, records the buffer's
SHA-256; a buffer it does not record (placed beside a prior saved without one) or another one
is refused, and so are members the format does not name, a ``pos`` outside the buffer and a
``full`` that is not a boolean, each naming the file."""

from __future__ import annotations

import hashlib
import io
import zipfile
from pathlib import Path

import numpy as np
import pytest
from acg_sb3 import DDPGLearner
from acg_sb3.replay import DIGEST_MEMBER, REPLAY_SUFFIX

from ..sb3.sb3_helpers import point_factory, spec
from ..sb3.test_transfer import FAST, make_prior

pytestmark = pytest.mark.slow


def _build(tmp_path: Path, prior: str):
    learner = DDPGLearner(**FAST, carry_replay_buffer=True)
    return learner.build_model(spec(tmp_path, budget=100, prior=prior), point_factory()())


def _rewrite(replay: Path, prior: str, **changes: object) -> None:
    """Rewrite the buffer with ``changes`` (``None``: drop the member) and record its new
    SHA-256 in the prior, as someone who controls both files would: the content is judged."""
    with np.load(replay) as data:
        arrays = {k: data[k] for k in data.files}
    for key, value in changes.items():
        if value is None:
            arrays.pop(key)
        else:
            arrays[key] = np.asarray(value)
    out = io.BytesIO()
    np.savez(out, **arrays)  # type: ignore[arg-type]
    replay.write_bytes(out.getvalue())
    with zipfile.ZipFile(prior) as archive:
        members = {n: archive.read(n) for n in archive.namelist() if n != DIGEST_MEMBER}
    members[DIGEST_MEMBER] = hashlib.sha256(replay.read_bytes()).hexdigest().encode()
    with zipfile.ZipFile(prior, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)


def test_an_unrecorded_buffer_beside_a_prior_is_refused(tmp_path: Path) -> None:
    carried = make_prior(tmp_path / "a", carry_replay_buffer=True)
    prior = make_prior(tmp_path / "b")  # saved without a buffer: it records none
    Path(prior + REPLAY_SUFFIX).write_bytes(Path(carried + REPLAY_SUFFIX).read_bytes())
    with pytest.raises(ValueError, match="records no SHA-256") as caught:
        _build(tmp_path, prior)
    assert prior + REPLAY_SUFFIX in str(caught.value)


def test_a_buffer_changed_after_its_prior_was_saved_is_refused(tmp_path: Path) -> None:
    prior = make_prior(tmp_path, carry_replay_buffer=True)
    replay = Path(prior + REPLAY_SUFFIX)
    with np.load(replay) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["rewards"] = arrays["rewards"] + 1.0
    with open(replay, "wb") as f:
        np.savez(f, **arrays)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="SHA-256 differs"):
        _build(tmp_path, prior)


@pytest.mark.parametrize(
    ("changes", "named"),
    [
        ({"pos": 10**9}, "pos is int64[] 1000000000"),
        ({"pos": -1}, "pos is int64[] -1"),
        ({"pos": 1.5}, "pos is float64"),
        ({"pos": None}, "pos is None"),
        ({"full": [True, False]}, "full is bool[2]"),
        ({"full": 1}, "full is int64"),
        ({"extra": np.zeros(8)}, "member 'extra.npy' is not one of the format's"),
    ],
    ids=[
        "pos past the end",
        "pos negative",
        "pos a float",
        "no pos",
        "full a vector",
        "full an int",
        "an extra member",
    ],
)
def test_a_recorded_buffer_out_of_range_is_refused(tmp_path: Path, changes, named) -> None:
    prior = make_prior(tmp_path, carry_replay_buffer=True)
    _rewrite(Path(prior + REPLAY_SUFFIX), prior, **changes)
    with pytest.raises(ValueError, match="replay buffer") as caught:
        _build(tmp_path, prior)
    assert named in str(caught.value), caught.value


def test_a_recorded_buffer_is_carried(tmp_path: Path) -> None:
    prior = make_prior(tmp_path, carry_replay_buffer=True)
    with zipfile.ZipFile(prior) as archive:
        assert DIGEST_MEMBER in archive.namelist()
    model = _build(tmp_path, prior)
    assert model.replay_buffer.size() == 149
