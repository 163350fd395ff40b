"""Convert policies between the batched learners (``.npz`` + JSON header) and SB3 zips: a
``batched-ddpg`` policy and an SB3 ``DDPG`` zip, ``batched-td3`` and ``TD3``, ``batched-sac``
and ``SAC``, both ways.

* :func:`to_sb3`: a batched policy as an SB3 zip of its algorithm and shapes (every network,
  every target, every Adam state and, for SAC, the learned entropy coefficient and its Adam
  state), which ``stable_baselines3.<ALGO>.load``, the ``ddpg``/``td3``/``sac`` learners (as a
  prior) and any tool that reads SB3 zips open;
* :func:`from_sb3`: an SB3 DDPG, TD3 or SAC zip (written by the SB3 learners or by SB3 itself)
  as a batched policy, so that an SB3-trained policy becomes a prior here. The zip is read
  without unpickling: its JSON ``data`` record and its ``.pth`` state dicts with
  ``torch.load(weights_only=True)`` (``acg_sb3.backends``). A zip trained with ``normalize``
  (VecNormalize's statistics inside, ``acg_vecnormalize.json``) is refused
  (:func:`refuse_normalised`): these learners feed the policy raw observations.

SB3's ``Linear`` keeps ``(out, in)`` weights, these learners ``(in, out)``: weights and Adam
moments are transposed on the way. SB3 keeps one Adam over both critics (TD3, SAC) and one over
the SAC actor's trunk and both heads; Adam is elementwise, so its state is the same numbers
as this learner's per-network states (batched-td3 keeps one per critic, with equal step
counts). ``python -m acg_batched.convert SRC DST [--algorithm ddpg|td3|sac]`` converts by the
files' suffixes (``.npz`` → ``.zip`` or ``.zip`` → ``.npz``); the algorithm is read from the
file, and ``--algorithm`` refuses a file of another one.
"""

from __future__ import annotations

import sys
import zipfile
from dataclasses import dataclass
from typing import Any

import numpy as np

from .policy import PolicyHeader, read_policy, write_policy

__all__ = ["ALGORITHMS", "from_sb3", "main", "refuse_normalised", "to_sb3"]

#: the algorithms converted, each with its SB3 class's name
ALGORITHMS = {"ddpg": "DDPG", "td3": "TD3", "sac": "SAC"}


@dataclass(frozen=True)
class _Linear:
    """One ``Linear`` layer in both files: our arrays ``{ours}[0]`` (weight) and ``{ours}[1]``
    (bias), SB3's ``{theirs}.weight`` and ``.bias``; and, unless it is a target, its Adam
    moments ``{opt}.m{moment}[k]`` here and entries ``index`` (weight), ``index + 1`` (bias) of
    SB3's optimiser record ``record``."""

    ours: str
    theirs: str
    opt: str | None = None
    moment: str = ""
    record: str = ""
    index: int = 0


def _chain(
    ours: str, theirs: list[str], opt: str | None, moment: str, record: str, start: int
) -> list[_Linear]:
    return [
        _Linear(f"{ours}[{n}]", t, opt, f"{moment}[{n}]", record, start + 2 * n)
        for n, t in enumerate(theirs)
    ]


def _layout(algorithm: str, hidden: int) -> list[_Linear]:
    """Every ``Linear`` of ``algorithm`` with ``hidden`` hidden layers, SB3's optimiser order."""
    seq = [f"{{}}.{2 * n}" for n in range(hidden + 1)]  # Linear, ReLU, ..., Linear (, Tanh)

    def net(name: str) -> list[str]:
        return [s.format(name) for s in seq]

    critics = ["critic.qf0"] + (["critic.qf1"] if algorithm != "ddpg" else [])
    layers: list[_Linear] = []
    if algorithm == "sac":
        trunk = [f"actor.latent_pi.{2 * n}" for n in range(hidden)] + ["actor.mu"]
        layers += _chain(".actor", trunk, ".actor_opt", "[0]", "actor.optimizer", 0)
        layers.append(
            _Linear(
                ".log_std",
                "actor.log_std",
                ".actor_opt",
                "[1]",
                "actor.optimizer",
                2 * (hidden + 1),
            )
        )
    else:
        layers += _chain(".actor", net("actor.mu"), ".actor_opt", "", "actor.optimizer", 0)
        layers += _chain(".actor_target", net("actor_target.mu"), None, "", "", 0)
    size = 2 * (hidden + 1)  # optimiser entries of one critic
    for i, critic in enumerate(critics):
        name = ".critic" if i == 0 else ".critic2"
        if algorithm == "sac":  # one Adam over both critics, here as in SB3
            opt, moment = ".critic_opt", f"[{i}]"
        else:
            opt, moment = f"{name}_opt", ""
        layers += _chain(name, net(critic), opt, moment, "critic.optimizer", i * size)
        target = critic.replace("critic.", "critic_target.")
        layers += _chain(f"{name}_target", net(target), None, "", "", 0)
    return layers


def _optimisers(layers: list[_Linear]) -> list[str]:
    return sorted({layer.opt for layer in layers if layer.opt})


def to_sb3(
    source: str,
    destination: str,
    *,
    observation_space: Any = None,
    action_space: Any = None,
    algorithm: str | None = None,
) -> str:
    """Write the batched policy ``source`` as an SB3 zip of its algorithm; the zip's path.

    :param observation_space: the task's (default: an unbounded ``float64`` Box of the header's
        size, as the pendulum's); give the task's own when the zip is to be an SB3 prior, whose
        spaces the SB3 learners compare.
    :param action_space: default: a ``float32`` Box with the header's bounds.
    :param algorithm: refuse a policy of another algorithm (default: any of :data:`ALGORITHMS`).
    :raises ValueError: naming the file when it is of another algorithm.
    """
    import gymnasium as gym
    import stable_baselines3
    import torch

    arrays, header = read_policy(source)
    _expect(source, header.algorithm, algorithm, "batched")
    obs = observation_space or gym.spaces.Box(-np.inf, np.inf, (header.obs_dim,), np.float64)
    act = action_space or gym.spaces.Box(
        np.asarray(header.action_low, np.float32), np.asarray(header.action_high, np.float32)
    )
    cls = getattr(stable_baselines3, ALGORITHMS[header.algorithm])
    model = cls(
        "MlpPolicy",
        _spaces_env(obs, act),
        policy_kwargs={"net_arch": list(header.net_arch)},
        device="cpu",
    )
    layers = _layout(header.algorithm, len(header.net_arch))
    state = model.policy.state_dict()
    for layer in layers:
        w, b = arrays[f"{layer.ours}[0]"], arrays[f"{layer.ours}[1]"]
        state[f"{layer.theirs}.weight"] = torch.as_tensor(w.T.copy())
        state[f"{layer.theirs}.bias"] = torch.as_tensor(b.copy())
    model.policy.load_state_dict(state)
    optimisers = {
        "actor.optimizer": model.actor.optimizer,
        "critic.optimizer": model.critic.optimizer,
    }
    params = {r: [p for g in o.param_groups for p in g["params"]] for r, o in optimisers.items()}
    for layer in layers:
        if layer.opt is None or float(arrays[f"{layer.opt}.steps"]) == 0:
            continue
        steps = torch.tensor(float(arrays[f"{layer.opt}.steps"]))
        for k in (0, 1):  # weight, bias
            m = arrays[f"{layer.opt}.m{layer.moment}[{k}]"]
            v = arrays[f"{layer.opt}.v{layer.moment}[{k}]"]
            m, v = (m.T, v.T) if k == 0 else (m, v)
            optimisers[layer.record].state[params[layer.record][layer.index + k]] = {
                "step": steps.clone(),
                "exp_avg": torch.as_tensor(m.copy()),
                "exp_avg_sq": torch.as_tensor(v.copy()),
            }
    if header.algorithm == "sac":
        _entropy_to_sb3(model, arrays)
    path = destination if destination.endswith(".zip") else destination + ".zip"
    model.save(path)
    return path


def _entropy_to_sb3(model: Any, arrays: dict[str, np.ndarray]) -> None:
    """SAC's learned entropy coefficient (SB3's ``ent_coef = "auto"``) and its Adam state."""
    import torch

    with torch.no_grad():
        model.log_ent_coef.copy_(torch.as_tensor(arrays[".log_ent_coef"]).reshape(1))
    steps = float(arrays[".ent_coef_opt.steps"])
    if steps > 0:
        model.ent_coef_optimizer.state[model.log_ent_coef] = {
            "step": torch.tensor(steps),
            "exp_avg": torch.as_tensor(arrays[".ent_coef_opt.m"]).reshape(1).clone(),
            "exp_avg_sq": torch.as_tensor(arrays[".ent_coef_opt.v"]).reshape(1).clone(),
        }


def _kind(policy: Any) -> str | None:
    """The algorithm of an SB3 policy state dict, by its modules (``None``: none of ours)."""
    if not isinstance(policy, dict):
        return None
    if "actor.latent_pi.0.weight" in policy and "critic.qf1.0.weight" in policy:
        return "sac"
    if "actor.mu.0.weight" not in policy or "critic.qf0.0.weight" not in policy:
        return None
    return "td3" if "critic.qf1.0.weight" in policy else "ddpg"


def _expect(path: str, found: str | None, wanted: str | None, what: str) -> None:
    accepted = ", ".join(f"{what} {a}" for a in ([wanted] if wanted else list(ALGORITHMS)))
    if found is None or found not in ALGORITHMS or (wanted is not None and found != wanted):
        article = "an" if what == "SB3" else "a"
        described = (
            f"{article} {what} {found} policy"
            if found
            else f"not {article} {what} DDPG, TD3 or SAC policy"
        )
        raise ValueError(f"{path}: {described}; accepted: {accepted}")


def refuse_normalised(path: str, named: str) -> None:
    """Refuse the SB3 zip ``path`` when it was trained with ``normalize`` (it holds
    VecNormalize's statistics): the batched learners neither normalise observations nor carry
    the statistics, so its networks would act on inputs they were not trained on. A file that
    is not a zip, or cannot be read, is left to the reader that follows.

    :param named: how the message names the file (``path`` itself, or ``prior policy PATH``).
    :raises ValueError: one line naming the file.
    """
    from .sb3 import STATS_MEMBER

    try:
        with zipfile.ZipFile(path) as archive:
            normalised = STATS_MEMBER in archive.namelist()
    except (OSError, zipfile.BadZipFile):
        return
    if normalised:
        raise ValueError(
            f"{named}: an SB3 policy trained with normalised observations (normalize = true: "
            f"its VecNormalize statistics, {STATS_MEMBER}, are in the zip), which the batched "
            "learners cannot apply; accepted: an SB3 DDPG, TD3 or SAC policy trained with "
            "normalize = false"
        )


def from_sb3(source: str, destination: str, *, algorithm: str | None = None) -> str:
    """Write the SB3 DDPG, TD3 or SAC zip ``source`` as a batched policy; the ``.npz``'s path.

    :param algorithm: refuse a zip of another algorithm (default: any of :data:`ALGORITHMS`).
    :raises ValueError: naming the file when it is not an SB3 DDPG, TD3 or SAC policy of ReLU
        layers (or not of ``algorithm``), or was trained with ``normalize``.
    """
    from .sb3 import read_spaces, read_tensors

    refuse_normalised(source, source)
    obs, act = read_spaces(source)
    tensors = read_tensors(source)
    policy = tensors.get("policy")
    kind = _kind(policy)
    _expect(source, kind, algorithm, "SB3")
    assert isinstance(policy, dict) and kind is not None
    trunk = "actor.latent_pi." if kind == "sac" else "actor.mu."
    weights = sorted(
        int(k[len(trunk) :].split(".")[0])
        for k in policy
        if k.startswith(trunk) and k.endswith(".weight")
    )
    if kind != "sac":
        weights = weights[:-1]  # the mean layer is the Sequential's last
    arch = tuple(int(policy[f"{trunk}{i}.weight"].shape[0]) for i in weights)
    layers = _layout(kind, len(arch))
    arrays: dict[str, np.ndarray] = {}
    for layer in layers:
        arrays[f"{layer.ours}[0]"] = policy[f"{layer.theirs}.weight"].numpy().T.copy()
        arrays[f"{layer.ours}[1]"] = policy[f"{layer.theirs}.bias"].numpy().copy()
    steps: dict[str, int] = {}
    for layer in layers:
        if layer.opt is None:
            continue
        state = dict(tensors.get(layer.record, {}).get("state", {}))
        for k in (0, 1):
            shape = arrays[f"{layer.ours}[{k}]"].shape
            entry = state.get(layer.index + k)
            m = v = np.zeros(shape, np.float32)
            if entry is not None:
                m, v = entry["exp_avg"].numpy(), entry["exp_avg_sq"].numpy()
                m, v = (m.T, v.T) if k == 0 else (m, v)
                steps[layer.opt] = int(entry["step"])
            arrays[f"{layer.opt}.m{layer.moment}[{k}]"] = np.ascontiguousarray(m, np.float32)
            arrays[f"{layer.opt}.v{layer.moment}[{k}]"] = np.ascontiguousarray(v, np.float32)
    for opt in _optimisers(layers):
        arrays[f"{opt}.steps"] = np.asarray(steps.get(opt, 0), np.int32)
    if kind == "sac":
        arrays.update(_entropy_from_sb3(tensors))
    header = PolicyHeader(
        obs_dim=int(np.prod(obs["_shape"])),
        act_dim=int(np.prod(act["_shape"])),
        net_arch=arch,
        action_low=tuple(float(x) for x in _bounds(act["low"])),
        action_high=tuple(float(x) for x in _bounds(act["high"])),
        task={},
        algorithm=kind,
    )
    return write_policy(destination, arrays, header)


def _entropy_from_sb3(tensors: dict[str, Any]) -> dict[str, np.ndarray]:
    """SAC's entropy coefficient: SB3 keeps ``log_ent_coef`` (learned) or ``ent_coef_tensor``
    (fixed) among its ``pytorch_variables``, and the learned one's Adam state."""
    variables = tensors.get("pytorch_variables") or {}
    if "log_ent_coef" in variables:
        log_alpha = float(variables["log_ent_coef"].detach().reshape(-1)[0])
    else:
        log_alpha = float(np.log(float(variables.get("ent_coef_tensor", 1.0))))
    entry = dict(tensors.get("ent_coef_optimizer", {}).get("state", {})).get(0)
    m = v = 0.0
    steps = 0
    if entry is not None:
        m, v = float(entry["exp_avg"].reshape(-1)[0]), float(entry["exp_avg_sq"].reshape(-1)[0])
        steps = int(entry["step"])
    return {
        ".log_ent_coef": np.asarray(log_alpha, np.float32),
        ".ent_coef_opt.m": np.asarray(m, np.float32),
        ".ent_coef_opt.v": np.asarray(v, np.float32),
        ".ent_coef_opt.steps": np.asarray(steps, np.int32),
    }


def _bounds(text: str) -> list[float]:
    """SB3 writes a Box's bounds as ``str`` of the array (``[-1.]``)."""
    return [float(x) for x in str(text).strip("[]").split()]


def _spaces_env(observation_space: Any, action_space: Any) -> Any:
    """An environment with only the spaces SB3 needs to build a model (never stepped)."""
    import gymnasium as gym

    env = gym.Env()
    env.observation_space, env.action_space = observation_space, action_space
    return env


_USAGE = (
    "usage: python -m acg_batched.convert SRC.npz DST.zip | SRC.zip DST.npz "
    "[--algorithm ddpg|td3|sac]"
)


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    algorithm = None
    if "--algorithm" in args:
        at = args.index("--algorithm")
        algorithm = args[at + 1] if at + 1 < len(args) else ""
        del args[at : at + 2]
        if algorithm not in ALGORITHMS:
            print(f"--algorithm {algorithm!r}: accepted: ddpg, td3, sac", file=sys.stderr)
            return 2
    if len(args) != 2 or not (
        (args[0].endswith(".npz") and args[1].endswith(".zip"))
        or (args[0].endswith(".zip") and args[1].endswith(".npz"))
    ):
        print(_USAGE, file=sys.stderr)
        return 2
    try:
        if args[0].endswith(".npz"):
            out = to_sb3(*args, algorithm=algorithm)
        else:
            out = from_sb3(*args, algorithm=algorithm)
    except (OSError, ValueError, KeyError) as exc:
        message = str(exc)
        print(message if message.startswith(args[0]) else f"{args[0]}: {message}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
