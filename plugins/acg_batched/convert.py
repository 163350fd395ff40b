"""Convert policies between ``batched-ddpg`` (``.npz`` + JSON header) and SB3 DDPG zips.

* :func:`to_sb3`: a ``batched-ddpg`` policy as an SB3 ``DDPG`` zip of the same shapes (actor,
  critic, both targets and both Adam states), which ``stable_baselines3.DDPG.load``, the
  ``ddpg`` learner (as a prior) and any tool that reads SB3 zips open;
* :func:`from_sb3`: an SB3 DDPG zip (written by the ``ddpg`` learner, or by SB3 itself) as a
  ``batched-ddpg`` policy, so that an SB3-trained policy becomes a prior here. The zip is read
  without unpickling: its JSON ``data`` record and its ``.pth`` state dicts with
  ``torch.load(weights_only=True)`` (``acg_sb3.backends``).

SB3's ``Linear`` keeps ``(out, in)`` weights, this learner ``(in, out)``: weights and Adam
moments are transposed on the way. ``python -m acg_batched.convert SRC DST`` converts by the
files' suffixes (``.npz`` → ``.zip`` or ``.zip`` → ``.npz``).
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from .policy import PolicyHeader, read_policy, write_policy

__all__ = ["from_sb3", "main", "to_sb3"]

# SB3's module paths of each network, in this learner's order (actor, critic, their targets)
_NETS = {"actor": "actor.mu", "critic": "critic.qf0"}
_TARGETS = {"actor_target": "actor_target.mu", "critic_target": "critic_target.qf0"}
_OPTIMISERS = {
    "actor_opt": ("actor", "actor.optimizer"),
    "critic_opt": ("critic", "critic.optimizer"),
}


def _layers(arch: tuple[int, ...]) -> list[int]:
    """The indices of SB3's ``Linear`` modules in its ``Sequential`` (ReLU between them)."""
    return [2 * i for i in range(len(arch) + 1)]


def to_sb3(
    source: str,
    destination: str,
    *,
    observation_space: Any = None,
    action_space: Any = None,
) -> str:
    """Write the ``batched-ddpg`` policy ``source`` as an SB3 DDPG zip; the zip's path.

    :param observation_space: the task's (default: an unbounded ``float64`` Box of the header's
        size, as the pendulum's); give the task's own when the zip is to be an SB3 prior, whose
        spaces the ``ddpg`` learner compares.
    :param action_space: default: a ``float32`` Box with the header's bounds.
    """
    import gymnasium as gym
    import torch
    from stable_baselines3 import DDPG

    arrays, header = read_policy(source)
    obs = observation_space or gym.spaces.Box(-np.inf, np.inf, (header.obs_dim,), np.float64)
    act = action_space or gym.spaces.Box(
        np.asarray(header.action_low, np.float32), np.asarray(header.action_high, np.float32)
    )
    model = DDPG(
        "MlpPolicy",
        _spaces_env(obs, act),
        policy_kwargs={"net_arch": list(header.net_arch)},
        device="cpu",
    )
    state = model.policy.state_dict()
    for ours, theirs in {**_NETS, **_TARGETS}.items():
        for n, layer in enumerate(_layers(header.net_arch)):
            w, b = arrays[f".{ours}[{n}][0]"], arrays[f".{ours}[{n}][1]"]
            state[f"{theirs}.{layer}.weight"] = torch.as_tensor(w.T.copy())
            state[f"{theirs}.{layer}.bias"] = torch.as_tensor(b.copy())
    model.policy.load_state_dict(state)
    for ours, (net, _) in _OPTIMISERS.items():
        optimiser = getattr(model.policy, net).optimizer
        params = list(getattr(model.policy, net).parameters())
        steps = float(arrays[f".{ours}.steps"])
        for n in range(len(header.net_arch) + 1):
            for k in (0, 1):  # weight, bias
                m, v = arrays[f".{ours}.m[{n}][{k}]"], arrays[f".{ours}.v[{n}][{k}]"]
                m, v = (m.T, v.T) if k == 0 else (m, v)
                if steps > 0:
                    optimiser.state[params[2 * n + k]] = {
                        "step": torch.tensor(steps),
                        "exp_avg": torch.as_tensor(m.copy()),
                        "exp_avg_sq": torch.as_tensor(v.copy()),
                    }
    path = destination if destination.endswith(".zip") else destination + ".zip"
    model.save(path)
    return path


def from_sb3(source: str, destination: str) -> str:
    """Write the SB3 DDPG zip ``source`` as a ``batched-ddpg`` policy; the ``.npz``'s path.

    :raises ValueError: naming the file when it is not a DDPG zip of ReLU layers this learner
        has (an actor ``mu`` and one critic ``qf0``).
    """
    from acg_sb3.backends import read_spaces, read_tensors

    obs, act = read_spaces(source)
    tensors = read_tensors(source)
    policy = tensors.get("policy")
    if (
        not isinstance(policy, dict)
        or "critic.qf0.0.weight" not in policy
        or any(k.startswith("critic.qf1.") for k in policy)
    ):
        raise ValueError(f"{source}: not an SB3 DDPG policy (an actor mu and one critic qf0)")
    layers = sorted(
        int(k.split(".")[2]) for k in policy if k.startswith("actor.mu.") and k.endswith("weight")
    )
    arch = tuple(int(policy[f"actor.mu.{i}.weight"].shape[0]) for i in layers[:-1])
    arrays: dict[str, np.ndarray] = {}
    for ours, theirs in {**_NETS, **_TARGETS}.items():
        for n, layer in enumerate(layers):
            arrays[f".{ours}[{n}][0]"] = policy[f"{theirs}.{layer}.weight"].numpy().T.copy()
            arrays[f".{ours}[{n}][1]"] = policy[f"{theirs}.{layer}.bias"].numpy().copy()
    for ours, (net, record) in _OPTIMISERS.items():
        state = dict(tensors.get(record, {}).get("state", {}))
        steps = 0
        for n in range(len(layers)):
            for k in (0, 1):
                shape = arrays[f".{net}[{n}][{k}]"].shape
                entry = state.get(2 * n + k)
                m = v = np.zeros(shape, np.float32)
                if entry is not None:
                    m, v = entry["exp_avg"].numpy(), entry["exp_avg_sq"].numpy()
                    m, v = (m.T, v.T) if k == 0 else (m, v)
                    steps = int(entry["step"])
                arrays[f".{ours}.m[{n}][{k}]"] = np.ascontiguousarray(m, np.float32)
                arrays[f".{ours}.v[{n}][{k}]"] = np.ascontiguousarray(v, np.float32)
        arrays[f".{ours}.steps"] = np.asarray(steps, np.int32)
    header = PolicyHeader(
        obs_dim=int(np.prod(obs["_shape"])),
        act_dim=int(np.prod(act["_shape"])),
        net_arch=arch,
        action_low=tuple(float(x) for x in _bounds(act["low"])),
        action_high=tuple(float(x) for x in _bounds(act["high"])),
        task={},
    )
    return write_policy(destination, arrays, header)


def _bounds(text: str) -> list[float]:
    """SB3 writes a Box's bounds as ``str`` of the array (``[-1.]``)."""
    return [float(x) for x in str(text).strip("[]").split()]


def _spaces_env(observation_space: Any, action_space: Any) -> Any:
    """An environment with only the spaces SB3 needs to build a model (never stepped)."""
    import gymnasium as gym

    env = gym.Env()
    env.observation_space, env.action_space = observation_space, action_space
    return env


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2 or not (
        (args[0].endswith(".npz") and args[1].endswith(".zip"))
        or (args[0].endswith(".zip") and args[1].endswith(".npz"))
    ):
        print(
            "usage: python -m acg_batched.convert SRC.npz DST.zip | SRC.zip DST.npz",
            file=sys.stderr,
        )
        return 2
    try:
        out = to_sb3(*args) if args[0].endswith(".npz") else from_sb3(*args)
    except (OSError, ValueError, KeyError) as exc:
        print(f"{args[0]}: {exc}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
