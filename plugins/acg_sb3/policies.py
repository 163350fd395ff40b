"""Which SB3 policy an attempt builds, from the task's observation space (as SB3 and RL Zoo
users choose it), and the observation space as SB3 stores it in a policy zip.

* a ``gymnasium.spaces.Dict`` observation: ``MultiInputPolicy`` (SB3's ``CombinedExtractor``;
  off-policy algorithms then keep a ``DictReplayBuffer``);
* an image ``Box`` (SB3's own test, :func:`stable_baselines3.common.preprocessing.is_image_space`:
  3 dimensions, ``uint8``, bounds 0 and 255): ``CnnPolicy`` (NatureCNN);
* anything else: ``MlpPolicy``.

``policy = "..."`` in ``[learner]`` overrides the choice; :func:`check_policy` refuses, before
any training, a policy that cannot take the space. ``backend = "jax"`` (SBX) builds
``MlpPolicy`` only. Everything here runs where gymnasium is imported (the space is at hand);
Stable-Baselines3 (and torch) is imported only for a 3-dimensional ``Box``, the one space whose
answer needs SB3's test.
"""

from __future__ import annotations

from typing import Any

from acg_core.errors import OptionError

__all__ = ["MIN_CNN_SIDE", "POLICIES", "check_policy", "policy_for", "stored_observation_space"]

#: the policies a config may name
POLICIES = ("MlpPolicy", "CnnPolicy", "MultiInputPolicy")
#: the smallest height and width SB3's default NatureCNN takes (kernels 8/4, 4/2, 3/1)
MIN_CNN_SIDE = 36


def _is_dict(space: Any) -> bool:
    import gymnasium

    return isinstance(space, gymnasium.spaces.Dict)


def _is_image(space: Any) -> bool:
    import gymnasium

    if not isinstance(space, gymnasium.spaces.Box) or len(space.shape) != 3:
        return False
    from stable_baselines3.common.preprocessing import is_image_space

    return bool(is_image_space(space))


def policy_for(observation_space: Any, backend: str = "torch") -> str:
    """The policy SB3/RL Zoo users would build for ``observation_space``: ``MultiInputPolicy``
    for a ``Dict``, ``CnnPolicy`` for an image ``Box``, else ``MlpPolicy`` (always
    ``MlpPolicy`` on ``backend = "jax"``)."""
    if backend != "torch":
        return "MlpPolicy"
    if _is_dict(observation_space):
        return "MultiInputPolicy"
    if _is_image(observation_space):
        return "CnnPolicy"
    return "MlpPolicy"


def _image_sides(space: Any) -> tuple[int, int]:
    """Height and width of an image space, channels first or last (SB3's rule)."""
    from stable_baselines3.common.preprocessing import is_image_space_channels_first

    shape = space.shape
    return (shape[1], shape[2]) if is_image_space_channels_first(space) else (shape[0], shape[1])


#: the spaces SB3 takes as an observation (or as an entry of a ``Dict`` one)
_SB3_SPACES = ("Box", "Discrete", "MultiDiscrete", "MultiBinary")


def _unsupported(space: Any) -> str | None:
    """The kind of (an entry of) ``space`` that no SB3 policy takes, or ``None``."""
    entries = space.spaces.values() if _is_dict(space) else (space,)
    for entry in entries:
        if type(entry).__name__ not in _SB3_SPACES:
            return type(entry).__name__
    return None


def _refusal(policy: str, space: Any) -> str | None:
    """Why ``policy`` cannot take ``space``, or ``None``."""
    kind = _unsupported(space)
    if kind is not None:
        where = "a Dict entry" if _is_dict(space) else "an observation"
        return f"cannot take {kind} as {where} (SB3 takes {', '.join(_SB3_SPACES)})"
    if policy == "MultiInputPolicy":
        return None if _is_dict(space) else "needs a Dict observation space"
    if _is_dict(space):
        return "cannot take a Dict observation space (MultiInputPolicy can)"
    if policy == "CnnPolicy":
        if not _is_image(space):
            return "needs an image observation space (a uint8 Box of 3 dimensions, 0 to 255)"
        if min(_image_sides(space)) < MIN_CNN_SIDE:
            return f"needs images of at least {MIN_CNN_SIDE}x{MIN_CNN_SIDE} (SB3's NatureCNN)"
    return None


def check_policy(options: dict[str, Any], observation_space: Any, task: str) -> None:
    """Refuse a task whose observation space the attempt's policy (the configured ``policy``,
    else :func:`policy_for`) cannot take.

    :raises OptionError: with key ``policy``, naming the space and what is accepted.
    """
    backend = str(options.get("backend", "torch"))
    given = options.get("policy")
    policy = str(given) if given is not None else policy_for(observation_space, backend)
    if backend != "torch" and _is_dict(observation_space):
        raise OptionError(
            f"backend = 'jax' (SBX) builds MlpPolicy only, which cannot take task {task}'s "
            f"observation space {observation_space}",
            key="backend",
            value=backend,
            accepted="'torch' (MultiInputPolicy) for a Dict observation space",
        )
    why = _refusal(policy, observation_space)
    if why is None:
        return
    fits = [p for p in POLICIES if _refusal(p, observation_space) is None]
    raise OptionError(
        f"{policy} {why}, but task {task}'s observation space is {observation_space}",
        key="policy",
        value=policy,
        accepted=f"{' or '.join(fits)} for this space, or leave it out"
        if fits
        else "no SB3 policy takes this space: wrap the env so that it gives one SB3 takes "
        "([parametriser] wrappers, e.g. gymnasium.wrappers.FilterObservation)",
    )


def stored_observation_space(space: Any) -> Any:
    """``space`` as SB3 records it in a policy zip: image ``Box`` es (alone or inside a
    ``Dict``) channels first, as SB3's ``VecTransposeImage`` presents them to the model."""
    import gymnasium

    if _is_dict(space):
        return gymnasium.spaces.Dict(
            {k: stored_observation_space(v) for k, v in space.spaces.items()}
        )
    if not _is_image(space):
        return space
    from stable_baselines3.common.preprocessing import is_image_space_channels_first
    from stable_baselines3.common.vec_env import VecTransposeImage

    if is_image_space_channels_first(space):
        return space
    return VecTransposeImage.transpose_space(space)
