"""A batch of attempts trained together: K environments stepped in a Python loop, one compiled
update of all K members per environment step (:class:`~acg_batched.program.Program`).

Each member is an attempt with everything of its own: its environments (training seeded with
``spec.seed``, evaluation with the SB3 learner's ``eval_seed``), its numpy generator
(exploration noise, warm-up actions, minibatch indices), its replay buffer, its networks and
optimiser states (from ``spec.seed`` or the prior's file), and its
:class:`acg_sb3.evaluation.AttemptCallback` -- the SB3 learner's rule for evaluation, solve
detection, budget, progress and cancellation, applied unchanged. The loop follows SB3's
``collect_rollouts``: act (uniform at random during warm-up, else the actor plus Gaussian
noise), step, count the timestep, run the callback, store the transition; after every
``train_freq``-th step, ``gradient_steps`` gradient steps (``-1``: ``train_freq``) of each
member past ``learning_starts`` (SB3's ``learn()``; the defaults 1 and 1: one per step). A
member's replay holds ``buffer_size`` transitions, or its budget's when that is less. A member
whose callback stops it (solved, budget, cancelled) is saved and yielded at once; its lane
stops training (masked) and its timesteps are its own.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acg_core.interfaces import (
    AttemptContext,
    AttemptOutcome,
    AttemptSpec,
    EnvFactory,
    ValueReceiver,
)

from .convert import refuse_normalised
from .ddpg import Hyper, Member, Minibatch
from .options import ent_coef_of, updates_of
from .policy import PolicyHeader, read_policy, write_policy
from .program import Program, stack, unstack
from .replay import Replay, capacity_for
from .sb3 import AttemptCallback, eval_seed, evaluate

__all__ = [
    "HostMember",
    "build_state",
    "first_evaluation",
    "hyper_of",
    "load_policy",
    "member_callback",
    "member_outcome",
    "train_batch",
]


def hyper_of(options: Mapping[str, Any]) -> Hyper:
    arch = tuple(int(n) for n in options["net_arch"])
    hyper = Hyper(
        learning_rate=float(options["learning_rate"]),
        batch_size=int(options["batch_size"]),
        tau=float(options["tau"]),
        gamma=float(options["gamma"]),
        actor_arch=arch,
        critic_arch=arch,
    )
    algorithm = str(options.get("algorithm", "ddpg"))
    if algorithm == "sac":
        learned, value = ent_coef_of(options["ent_coef"]) or (True, 1.0)
        entropy = options["target_entropy"]
        return hyper._replace(
            algorithm="sac",
            n_critics=2,
            ent_coef_auto=learned,
            ent_coef_init=value,
            target_entropy=None if entropy == "auto" else float(entropy),
        )
    if algorithm != "td3":
        return hyper
    return hyper._replace(
        algorithm="td3",
        n_critics=2,
        policy_delay=int(options["policy_delay"]),
        target_policy_noise=float(options["target_policy_noise"]),
        target_noise_clip=float(options["target_noise_clip"]),
    )


class _Actor:
    """The member's deterministic policy in numpy, as the callback's ``model``: SB3's
    ``predict`` and ``num_timesteps``, so :class:`AttemptCallback` and :func:`evaluate` run on
    it unchanged."""

    def __init__(self, low: np.ndarray, high: np.ndarray) -> None:
        self.low, self.high = low, high
        self.num_timesteps = 0
        self.gradient_steps = 1
        self.params: list[tuple[np.ndarray, np.ndarray]] | None = None
        self.source: Any = None  # () -> the actor's current params

    def predict(self, obs: Any, deterministic: bool = True) -> tuple[np.ndarray, None]:
        if self.params is None:
            self.params = self.source()
        x = np.asarray(obs, dtype=np.float32)
        for w, b in self.params[:-1]:
            x = np.maximum(x @ w + b, 0.0)
        w, b = self.params[-1]
        return self.unscale(np.tanh(x @ w + b)), None

    def unscale(self, scaled: np.ndarray) -> np.ndarray:
        return self.low + (scaled + 1.0) * 0.5 * (self.high - self.low)


@dataclass(kw_only=True)
class HostMember:
    """One attempt inside a batch, host side: what :func:`member_outcome` reads when it finishes.
    The CPU loop's member (here) and the on-device path's (:mod:`acg_batched.ondevice`) extend
    it."""

    index: int
    spec: AttemptSpec
    context: AttemptContext
    callback: AttemptCallback
    #: its training state: a :class:`ddpg.Member` (DDPG, TD3) or a :class:`sac.SACMember`
    #: (the state functions here take either: they work on any pytree of arrays)
    state: Any
    #: the training environment (a curriculum's reports ``curriculum_info``), or ``None``
    train_env: Any = None
    #: the prior's evaluation at t = 0 on transfer: (timesteps, mean return)
    first: tuple[int, float] | None = None
    first_steps: int = 0
    started: float = field(default_factory=time.perf_counter)

    @property
    def transfer(self) -> bool:
        return self.spec.prior_policy is not None


@dataclass(kw_only=True)
class _Member(HostMember):
    """One attempt of the CPU loop: its gym environments, actor, replay and noise."""

    eval_env: Any
    actor: _Actor
    learning_starts: int
    rng: np.random.Generator
    replay: Replay
    noise_std: float = 0.0
    obs: np.ndarray = field(default_factory=lambda: np.zeros(0))
    t: int = 0
    #: () -> the member's current state as host arrays (its lane's, once the batch runs)
    source: Any = None


def member_callback(
    options: Mapping[str, Any],
    spec: AttemptSpec,
    context: AttemptContext,
    *,
    eval_env: Any = None,
    evaluator: Callable[[], tuple[float, int]] | None = None,
) -> AttemptCallback:
    """The ``ddpg`` learner's rule for one member (evaluation, solve, budget, progress,
    cancellation): on ``eval_env``, or through ``evaluator`` (the on-device path's)."""
    return AttemptCallback(
        eval_env=eval_env,
        budget=spec.budget,
        threshold=spec.threshold,
        eval_every=int(options["eval_every"]),
        eval_episodes=int(options["eval_episodes"]),
        context=context,
        report_every=int(options["report_every"]),
        evaluator=evaluator,
    )


def build_state(
    program: Program, spec: AttemptSpec, obs_dim: int, act_dim: int, arch: tuple[int, ...]
) -> Member:
    """The member's networks and optimisers: the prior's (checked against the task's spaces
    and the network) or new ones from ``spec.seed``."""
    if spec.prior_policy is None:
        return program.init(spec.seed, obs_dim, act_dim)
    refuse_normalised(spec.prior_policy, f"prior policy {spec.prior_policy}")
    arrays, header = read_policy(spec.prior_policy)
    algorithm = program.hyper.algorithm
    if header.algorithm != algorithm:
        raise ValueError(
            f"prior policy {spec.prior_policy}: a batched-{header.algorithm} policy; accepted: "
            f"a batched-{algorithm} policy (python -m acg_batched.convert converts SB3 zips)"
        )
    if (header.obs_dim, header.act_dim, header.net_arch) != (obs_dim, act_dim, arch):
        raise ValueError(
            f"prior policy {spec.prior_policy}: observations {header.obs_dim}, actions "
            f"{header.act_dim}, net_arch {list(header.net_arch)}; this task and learner: "
            f"{obs_dim}, {act_dim}, {list(arch)}"
        )
    template = program.init(0, obs_dim, act_dim)
    return program.reseed(_from_arrays(template, arrays, spec.prior_policy), spec.seed)


def _names(state: Member) -> list[str]:
    import jax

    return [jax.tree_util.keystr(p) for p, _ in jax.tree_util.tree_flatten_with_path(state)[0]]


#: state that is the attempt's, not the policy's: not saved, set from the attempt's seed
_NOT_SAVED = (".key",)


def _to_arrays(state: Member) -> dict[str, np.ndarray]:
    import jax

    named = zip(_names(state), jax.tree.leaves(state), strict=True)
    return {name: leaf for name, leaf in named if name not in _NOT_SAVED}


def _from_arrays(template: Member, arrays: Mapping[str, np.ndarray], path: str) -> Member:
    import jax

    leaves = []
    for name, leaf in zip(_names(template), jax.tree.leaves(template), strict=True):
        if name in _NOT_SAVED:
            leaves.append(np.asarray(leaf))
            continue
        if name not in arrays or arrays[name].shape != np.shape(leaf):
            raise ValueError(f"prior policy {path}: array {name} missing or of another shape")
        leaves.append(np.asarray(arrays[name], dtype=np.asarray(leaf).dtype))
    return jax.tree.unflatten(jax.tree.structure(template), leaves)


def _open(
    index: int,
    spec: AttemptSpec,
    make_env: EnvFactory,
    context: AttemptContext,
    options: Mapping[str, Any],
    program: Program,
) -> _Member:
    # a curriculum method's spec evaluates on its own factory (Learner.separate_evaluation)
    train_env, eval_env = make_env(), (spec.eval_env or make_env)()
    try:
        space: Any = train_env.action_space  # a Box (checked by the spec's simulator)
        obs_space: Any = train_env.observation_space
        obs_dim = int(np.prod(obs_space.shape))
        act_dim = int(np.prod(space.shape))
        actor = _Actor(np.asarray(space.low, np.float32), np.asarray(space.high, np.float32))
        state = build_state(program, spec, obs_dim, act_dim, program.hyper.actor_arch)
    except BaseException:
        train_env.close()
        eval_env.close()
        raise
    callback = member_callback(options, spec, context, eval_env=eval_env)
    callback.model = actor
    # SB3 acts at random while t < learning_starts; on transfer that would discard the prior
    starts = 0 if spec.prior_policy is not None else int(options["learning_starts"])
    member = _Member(
        index=index,
        spec=spec,
        context=context,
        train_env=train_env,
        eval_env=eval_env,
        actor=actor,
        state=state,
        learning_starts=starts,
        rng=np.random.default_rng(spec.seed),
        # a ring of what the attempt can fill (a transfer carries no buffer here)
        replay=Replay(capacity_for(int(options["buffer_size"]), spec.budget), obs_dim, act_dim),
        callback=callback,
        noise_std=float(options["noise_std"]),
    )
    actor.source = lambda: [(w, b) for w, b in state.actor]
    member.source = lambda: member.state
    if isinstance(train_env, ValueReceiver) and train_env.accepts_values:
        train_env.accept_values(_Values(member))  # a curriculum that scores with values
    _seed_evaluation(member)
    obs, _ = train_env.reset(seed=spec.seed)
    member.obs = np.asarray(obs, np.float32).reshape(obs_dim)
    return member


class _Values:
    """The member's value estimates for a training environment that asks for them
    (:class:`~acg_core.interfaces.ValueReceiver`): as the SB3 learners estimate them for an
    off-policy actor-critic, the first critic at the deterministic action, ``Q₁(s, μ(s))``,
    read from the member's current networks."""

    def __init__(self, member: _Member) -> None:
        self.member = member

    def __call__(self, observations: Any) -> list[float]:
        state = self.member.source()
        obs_dim = np.shape(state.actor[0][0])[0]
        obs = np.asarray(observations, np.float32).reshape(-1, obs_dim)
        action = np.tanh(_numpy_mlp(state.actor, obs))
        q = _numpy_mlp(state.critic, np.concatenate([obs, action], axis=1))
        return [float(v) for v in q.reshape(-1)]


def _numpy_mlp(params: Any, x: np.ndarray) -> np.ndarray:
    for w, b in params[:-1]:
        x = np.maximum(x @ np.asarray(w) + np.asarray(b), 0.0)
    w, b = params[-1]
    return np.asarray(x @ np.asarray(w) + np.asarray(b))


def _seed_evaluation(m: _Member) -> None:
    seed = eval_seed(m.spec.seed)
    m.eval_env.reset(seed=seed)
    m.eval_env.action_space.seed(seed)


def first_evaluation(
    options: Mapping[str, Any], spec: AttemptSpec, make_env: EnvFactory
) -> tuple[float, int]:
    """The evaluation an attempt on ``spec`` runs at t = 0 (with ``evaluate_prior``), alone:
    zero-shot screening's (mean return, environment steps)."""
    hyper = hyper_of(options)
    program = Program.of(hyper, int(options["lanes"]))
    m = _open(0, spec, make_env, _Silent(), options, program)
    try:
        return evaluate(m.actor, m.eval_env, int(options["eval_episodes"]))
    finally:
        m.train_env.close()
        m.eval_env.close()


class _Acting:
    """A stored policy acting deterministically (what ``policy()`` returns): the evaluations'
    actor, in the action space's bounds."""

    def __init__(self, actor: _Actor) -> None:
        self.actor = actor

    def act(self, observation: Any) -> Any:
        return self.actor.predict(observation, deterministic=True)[0]


def load_policy(options: Mapping[str, Any], spec: AttemptSpec, make_env: EnvFactory) -> _Acting:
    """``spec.prior_policy`` loaded as a transfer loads it (:func:`build_state`), to act on
    ``spec.task``; nothing is written."""
    if spec.prior_policy is None:
        raise ValueError("policy() needs spec.prior_policy: the stored policy file to load")
    program = Program.of(hyper_of(options), int(options["lanes"]))
    env = make_env()
    try:
        space: Any = env.action_space
        obs_dim = int(np.prod(env.observation_space.shape or ()))
        act_dim = int(np.prod(space.shape))
        state = build_state(program, spec, obs_dim, act_dim, program.hyper.actor_arch)
    finally:
        env.close()
    actor = _Actor(np.asarray(space.low, np.float32), np.asarray(space.high, np.float32))
    actor.params = [(np.asarray(w), np.asarray(b)) for w, b in state.actor]
    actor.source = lambda: actor.params
    return _Acting(actor)


class _Silent:
    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        pass

    def cancelled(self) -> bool:
        return False


def member_outcome(
    m: HostMember, options: Mapping[str, Any], header: PolicyHeader
) -> AttemptOutcome:
    """A finished member's outcome, its policy written under ``header``: solved by the prior
    (t = 0), at the solving evaluation, or not within the budget; shared by the CPU loop and
    the on-device path (:mod:`acg_batched.ondevice`)."""
    cb = m.callback
    by_prior = m.first is not None and m.first[1] >= m.spec.threshold
    if by_prior or cb.solved_at is None:
        timesteps = 0 if by_prior else min(cb.timesteps, m.spec.budget)
    else:
        timesteps = cb.solved_at
    solved = by_prior or cb.solved
    m.context.report(timesteps)
    path = write_policy(m.spec.policy_path, _to_arrays(m.state), header)
    wall = time.perf_counter() - m.started
    return AttemptOutcome(
        solved=solved,
        timesteps=int(timesteps),
        curve=((m.first,) if m.first else ()) + tuple(cb.curve),
        policy=path,
        eval_timesteps=int(cb.eval_timesteps) + m.first_steps,
        info={
            "algorithm": str(options.get("algorithm", "ddpg")),
            "backend": "jax-batched",
            "lanes": int(options["lanes"]),
            "transfer": m.transfer,
            "cancelled": cb.cancelled,
            "wall_seconds": round(wall, 3),
            # a curriculum's training environment: steps and episodes per task (switching_env)
            **getattr(m.train_env, "curriculum_info", dict)(),
        },
    )


def _header(m: _Member, hyper: Hyper) -> PolicyHeader:
    return PolicyHeader(
        algorithm=hyper.algorithm,
        obs_dim=int(m.obs.shape[0]),
        act_dim=int(m.actor.low.shape[0]),
        net_arch=hyper.actor_arch,
        action_low=tuple(float(v) for v in m.actor.low),
        action_high=tuple(float(v) for v in m.actor.high),
        task=dict(m.spec.task.params),
    )


def _env_step(m: _Member, scaled_action: np.ndarray) -> None:
    """Act (warm-up: uniform; else the actor's action plus noise), step, store the
    transition (the terminal observation on truncation, ``done`` only on termination)."""
    if m.t < m.learning_starts:
        scaled_action = m.rng.uniform(-1.0, 1.0, size=m.actor.low.shape).astype(np.float32)
    if m.noise_std:
        scaled_action = scaled_action + m.rng.normal(0.0, m.noise_std, size=scaled_action.shape)
    scaled_action = np.clip(scaled_action, -1.0, 1.0).astype(np.float32)
    next_obs, reward, terminated, truncated, _ = m.train_env.step(m.actor.unscale(scaled_action))
    next_obs = np.asarray(next_obs, np.float32).reshape(m.obs.shape)
    m.replay.add(m.obs, scaled_action, float(reward), next_obs, bool(terminated))
    if terminated or truncated:
        obs, _ = m.train_env.reset()
        next_obs = np.asarray(obs, np.float32).reshape(m.obs.shape)
    m.obs = next_obs
    m.t += 1


def train_batch(
    options: Mapping[str, Any],
    specs: Sequence[AttemptSpec],
    make_envs: Sequence[EnvFactory],
    contexts: Sequence[AttemptContext],
) -> Iterator[tuple[int, AttemptOutcome]]:
    """Train ``specs`` together; yield ``(index, outcome)`` as each member finishes."""
    hyper = hyper_of(options)
    program = Program.of(hyper, int(options["lanes"]))
    members: list[_Member] = []
    try:
        for i, (spec, make_env, ctx) in enumerate(zip(specs, make_envs, contexts, strict=True)):
            members.append(_open(i, spec, make_env, ctx, options, program))
        yield from _run(members, options, program)
    finally:
        for m in members:
            m.train_env.close()
            m.eval_env.close()


def _prior_evaluations(members: list[_Member], options: Mapping[str, Any]) -> Iterator[_Member]:
    """On transfer (``evaluate_prior``): evaluate the prior at t = 0; yield the members it
    already solves."""
    for m in members:
        if m.transfer and options["evaluate_prior"]:
            mean, steps = evaluate(m.actor, m.eval_env, int(options["eval_episodes"]))
            m.actor.params = None
            m.first, m.first_steps = (0, mean), steps
            m.context.report(0, mean)
            if mean >= m.spec.threshold:
                yield m


def _run(
    members: list[_Member], options: Mapping[str, Any], program: Program
) -> Iterator[tuple[int, AttemptOutcome]]:
    hyper = program.hyper
    done = {m.index for m in _prior_evaluations(members, options)}
    for m in members:
        if m.index in done:
            yield m.index, member_outcome(m, options, _header(m, hyper))
    running = [m for m in members if m.index not in done]
    if not running:
        return
    groups = _Groups(members, program, hyper_batch=program.hyper.batch_size)
    train_freq, gradient_steps = updates_of(options)
    actions = groups.actions()
    while running:
        for m in running:
            _env_step(m, actions[m.index])
        still = []
        for m in running:
            m.actor.num_timesteps = m.t
            m.actor.params = None
            if m.callback._on_step():
                still.append(m)
                continue
            groups.pull(m)
            yield m.index, member_outcome(m, options, _header(m, hyper))
        running = still
        if running:
            # SB3's learn(): a rollout of train_freq steps, then gradient_steps gradient steps
            # (each lane past its learning_starts); every member is at the same t
            t = running[0].t
            rounds = gradient_steps if t % train_freq == 0 else 0
            actions = groups.step(running, rounds)


class _Groups:
    """The members' device state as groups of ``lanes`` lanes, and the host buffers of one
    step's inputs."""

    def __init__(self, members: list[_Member], program: Program, hyper_batch: int) -> None:
        self.members, self.program, self.lanes = members, program, program.lanes
        self.n = -(-len(members) // self.lanes)
        filler = members[0].state
        self.states = []
        for g in range(self.n):
            part = [m.state for m in members[g * self.lanes : (g + 1) * self.lanes]]
            self.states.append(stack(part + [filler] * (self.lanes - len(part))))
        obs_dim, act_dim = members[0].obs.shape[0], members[0].actor.low.shape[0]
        shape = (self.lanes, hyper_batch)
        self.smoothing = float(program.hyper.target_policy_noise)
        self.batch = [
            Minibatch(
                np.zeros((*shape, obs_dim), np.float32),
                np.zeros((*shape, act_dim), np.float32),
                np.zeros(shape, np.float32),
                np.zeros((*shape, obs_dim), np.float32),
                np.zeros(shape, np.float32),
                np.zeros((*shape, act_dim), np.float32) if self.smoothing > 0 else None,
            )
            for _ in range(self.n)
        ]
        self.inputs = [np.zeros((self.lanes, obs_dim), np.float32) for _ in range(self.n)]
        for m in members:
            g, lane = divmod(m.index, self.lanes)
            m.actor.source = self._actor_source(g, lane)
            m.source = self._source(g, lane)

    def _actor_source(self, g: int, lane: int) -> Any:
        return lambda: unstack(self.states[g].actor, lane)

    def _source(self, g: int, lane: int) -> Any:
        return lambda: unstack(self.states[g], lane)

    def actions(self) -> dict[int, np.ndarray]:
        for m in self.members:
            g, lane = divmod(m.index, self.lanes)
            self.inputs[g][lane] = m.obs
        out = [self.program.act(s, x) for s, x in zip(self.states, self.inputs, strict=True)]
        return {m.index: out[m.index // self.lanes][m.index % self.lanes] for m in self.members}

    def step(self, running: list[_Member], rounds: int = 1) -> dict[int, np.ndarray]:
        """``rounds`` gradient steps of every running lane past its ``learning_starts`` (each
        on a minibatch of its own), and the next actions; ``rounds = 0``: the actions alone
        (:meth:`Program.advance`). The calls depend on ``rounds`` only, never on the other
        lanes, so a member's numbers stay its own."""
        groups = sorted({m.index // self.lanes for m in running})
        for m in running:
            g, lane = divmod(m.index, self.lanes)
            self.inputs[g][lane] = m.obs
        out = {}
        if rounds == 0:
            for g in groups:
                self.states[g], out[g] = self.program.advance(self.states[g], self.inputs[g])
        for _ in range(rounds):
            train = self._sample(running)
            for g in groups:
                self.states[g], out[g] = self.program.step(
                    self.states[g], self.batch[g], self.inputs[g], train[g]
                )
        return {m.index: out[m.index // self.lanes][m.index % self.lanes] for m in running}

    def _sample(self, running: list[_Member]) -> list[np.ndarray]:
        """One gradient step's minibatches, drawn by each lane that trains; the train masks."""
        train = [np.zeros(self.lanes, bool) for _ in range(self.n)]
        for m in running:
            if m.t > m.learning_starts:
                g, lane = divmod(m.index, self.lanes)
                train[g][lane] = True
                batch = self.batch[g]
                m.replay.sample_into(m.rng, batch, lane)
                if batch.noise is not None:  # TD3's target smoothing, after the sample (SB3)
                    batch.noise[lane] = m.rng.normal(0.0, self.smoothing, batch.noise[lane].shape)
        return train

    def pull(self, m: _Member) -> None:
        """The member's final state, from its lane, for its policy file."""
        g, lane = divmod(m.index, self.lanes)
        m.state = unstack(self.states[g], lane)
