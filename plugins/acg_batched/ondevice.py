"""Training with the environments inside the compiled program (environments that offer a
functional form, :mod:`acg_core.functional`, e.g. the ``mjx`` simulator's).

The batch is the same as :mod:`acg_batched.training`'s -- groups of ``lanes`` members, each
member with its own seed-derived state, networks (new or the prior's) and
:class:`acg_sb3.evaluation.AttemptCallback` -- but a step of a member runs on the device:
act (uniform at random before ``learning_starts``, else the actor; plus Gaussian noise), the
environment's functional ``step``, the insert into the member's device ring buffer, the
episode's reset on termination or truncation, and one gradient step once past
``learning_starts`` (:func:`acg_batched.ddpg.member_step`, the CPU path's program). The steps
between two host events (a progress report, an evaluation, a budget) run as one
``jax.lax.fori_loop`` inside ``jit``; the host then applies the callback's rule unchanged, its
evaluation being ``eval_episodes`` deterministic episodes run on the device too.

Every random draw comes from JAX keys derived from the member's ``spec.seed`` (training) and
the SB3 learner's ``eval_seed(spec.seed)`` (evaluation), one stream per member, and lanes never
mix, so a member's curve is the same alone and in any batch of the same ``lanes``
(``tests/batched/test_ondevice.py``). The numbers differ from the CPU path's (numpy draws, the
CPU simulator): it is another simulator and another random stream, not a faster replay.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Hashable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from acg_core.functional import FunctionalEnv, functional_form
from acg_core.interfaces import AttemptContext, AttemptOutcome, AttemptSpec, EnvFactory
from acg_core.outcomes import NonFiniteObservation

from .ddpg import Hyper, Member, Minibatch, actor_forward, member_step
from .options import ON_DEVICE_ALGORITHMS
from .policy import PolicyHeader
from .program import Program, unstack
from .sb3 import eval_seed
from .training import HostMember, build_state, hyper_of, member_callback, member_outcome

__all__ = [
    "Offered",
    "Ring",
    "first_evaluation_on_device",
    "forms_of",
    "on_device",
    "train_on_device",
]


class Ring(NamedTuple):
    """One member's replay buffer on the device (``done``: terminated, not truncated)."""

    obs: jax.Array
    action: jax.Array
    reward: jax.Array
    next_obs: jax.Array
    done: jax.Array
    pos: jax.Array
    size: jax.Array


class Lane(NamedTuple):
    """Everything of one member that changes during a chunk."""

    member: Member
    env: Any
    obs: jax.Array
    action: jax.Array  # the actor's action on ``obs`` (before noise)
    episode: jax.Array  # steps of the current episode
    t: jax.Array  # training timesteps
    starts: jax.Array  # learning_starts (0 on transfer)
    key: jax.Array
    ring: Ring
    active: jax.Array
    #: the training timestep at which the environment first gave a non-finite observation
    #: or reward, -1 while it has not (the host raises NonFiniteObservation after the chunk)
    bad: jax.Array


class Task(NamedTuple):
    """What one lane's environment is: the task's parameters and its action bounds."""

    params: Any
    low: jax.Array
    high: jax.Array


class Static(NamedTuple):
    """The compiled program's constants."""

    hyper: Hyper
    noise_std: float
    episode_steps: int
    episodes: int  # per evaluation


class Offered(NamedTuple):
    """One environment's functional form, its gym action space and its simulator's name."""

    form: FunctionalEnv
    space: Any
    simulator: str


def forms_of(make_envs: Sequence[EnvFactory]) -> list[Offered] | None:
    """Each environment's functional form and action space, when every one offers it with one
    signature (they can share a compiled program); else ``None``. No environment is built
    unless every factory's simulator declares the form (:attr:`EnvFactory.functional`; any
    other callable that builds environments has none)."""
    if not all(getattr(make_env, "functional", False) for make_env in make_envs):
        return None
    forms = []
    for make_env in make_envs:
        env = make_env()
        try:
            form = functional_form(env)
            space = env.action_space
        finally:
            env.close()
        if form is None:
            return None
        forms.append(Offered(form, space, make_env.name))
    return forms if len({f.form.signature for f in forms}) == 1 else None


def on_device(options: Mapping[str, Any], make_envs: Sequence[EnvFactory]) -> Any:
    """The functional forms to train on (``on_device`` option: ``"auto"`` uses them when every
    environment offers them, ``true`` requires them, ``false`` never), or ``None``. The
    program does one gradient step per environment step: another ``train_freq`` or
    ``gradient_steps`` keeps the batch on the CPU loop (``true`` with them is refused when
    the options are validated)."""
    choice = options.get("on_device", "auto")
    if choice is False or options.get("algorithm", "ddpg") not in ON_DEVICE_ALGORITHMS:
        return None
    if (options.get("train_freq", 1), options.get("gradient_steps", 1)) != (1, 1):
        return None
    forms = forms_of(make_envs)
    if forms is None and choice is True:
        raise ValueError(
            "on_device = true, but not every environment of the batch offers a functional "
            "form with one signature (use simulator 'mjx', or on_device = \"auto\")"
        )
    return forms


# -- the device program ----------------------------------------------------------------------
def _unscale(task: Task, scaled: jax.Array) -> jax.Array:
    return task.low + (scaled + 1.0) * 0.5 * (task.high - task.low)


def _insert(ring: Ring, obs: Any, action: Any, reward: Any, next_obs: Any, done: Any) -> Ring:
    i = ring.pos
    capacity = ring.reward.shape[0]
    return Ring(
        ring.obs.at[i].set(obs),
        ring.action.at[i].set(action),
        ring.reward.at[i].set(reward),
        ring.next_obs.at[i].set(next_obs),
        ring.done.at[i].set(done),
        (i + 1) % capacity,
        jnp.minimum(ring.size + 1, capacity),
    )


def _sample(ring: Ring, key: jax.Array, n: int, noise: Any) -> Minibatch:
    idx = jax.random.randint(key, (n,), 0, jnp.maximum(ring.size, 1))
    return Minibatch(
        ring.obs[idx], ring.action[idx], ring.reward[idx], ring.next_obs[idx], ring.done[idx], noise
    )


def _lane_step(lane: Lane, task: Task, form: FunctionalEnv, static: Static) -> Lane:
    """One environment step and (past learning_starts) one gradient step of one member."""
    key, k_warm, k_noise, k_reset, k_batch, k_smooth = jax.random.split(lane.key, 6)
    shape = lane.action.shape
    warm = jax.random.uniform(k_warm, shape, jnp.float32, -1.0, 1.0)
    scaled = jnp.where(lane.t < lane.starts, warm, lane.action)
    if static.noise_std:
        scaled = scaled + static.noise_std * jax.random.normal(k_noise, shape, jnp.float32)
    scaled = jnp.clip(scaled, -1.0, 1.0)
    env, next_obs, reward, terminated = form.step(task.params, lane.env, _unscale(task, scaled))
    next_obs = next_obs.astype(jnp.float32)
    t = lane.t + 1
    episode = lane.episode + 1
    truncated = (episode >= static.episode_steps) & ~terminated
    ring = _insert(lane.ring, lane.obs, scaled, reward, next_obs, terminated.astype(jnp.float32))
    done = terminated | truncated
    fresh, fresh_obs = form.reset(task.params, k_reset)
    finite = jnp.all(jnp.isfinite(next_obs)) & jnp.isfinite(reward)
    finite = finite & (jnp.all(jnp.isfinite(fresh_obs)) | ~done)  # the next episode's start
    bad = jnp.where((lane.bad < 0) & ~finite & lane.active, t, lane.bad)
    env = jax.tree.map(lambda a, b: jnp.where(done, a, b), fresh, env)
    next_obs = jnp.where(done, fresh_obs.astype(jnp.float32), next_obs)
    hyper = static.hyper
    noise = None
    if hyper.target_policy_noise > 0:  # TD3's target smoothing
        size = (hyper.batch_size, *shape)
        noise = hyper.target_policy_noise * jax.random.normal(k_smooth, size, jnp.float32)
    batch = _sample(ring, k_batch, hyper.batch_size, noise)
    train = (t > lane.starts) & lane.active
    member, action = member_step(lane.member, batch, next_obs, train, hyper)
    return Lane(
        member,
        env,
        next_obs,
        action,
        jnp.where(done, 0, episode),
        t,
        lane.starts,
        key,
        ring,
        lane.active,
        bad,
    )


def _evaluate_lane(
    actor: Any, task: Task, key: jax.Array, form: FunctionalEnv, static: Static
) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """``eval_episodes`` deterministic episodes (run side by side); (mean return, steps, the
    stream's next key, whether an observation or reward was non-finite)."""
    key, sub = jax.random.split(key)
    starts = jax.vmap(form.reset, in_axes=(None, 0))(
        task.params, jax.random.split(sub, static.episodes)
    )
    state0, obs0 = starts

    def act(obs: jax.Array) -> jax.Array:
        return _unscale(task, actor_forward(actor, obs.astype(jnp.float32)))

    def cond(c: Any) -> Any:
        return jnp.any(~c[3]) & ~c[5]

    def body(c: Any) -> Any:
        state, obs, total, done, steps, bad = c
        new, new_obs, reward, terminated = jax.vmap(form.step, in_axes=(None, 0, 0))(
            task.params, state, jax.vmap(act)(obs)
        )
        finite = jnp.all(jnp.isfinite(new_obs), axis=-1) & jnp.isfinite(reward)
        bad = bad | jnp.any(~finite & ~done)
        n = steps + 1
        finished = terminated | (n >= static.episode_steps)
        total = jnp.where(done, total, total + reward)
        keep = lambda a, b: jnp.where(  # noqa: E731
            jnp.reshape(done, done.shape + (1,) * (a.ndim - 1)), b, a
        )
        state = jax.tree.map(keep, new, state)
        return state, keep(new_obs, obs), total, done | finished, jnp.where(done, steps, n), bad

    zeros = jnp.zeros(static.episodes, jnp.float32)
    init = (
        state0,
        obs0,
        zeros,
        jnp.zeros(static.episodes, bool),
        jnp.zeros(static.episodes, jnp.int32),
        jnp.zeros((), bool),
    )
    _, _, total, _, steps, bad = jax.lax.while_loop(cond, body, init)
    return jnp.mean(total), jnp.sum(steps), key, bad


_PROGRAMS: dict[tuple[Hashable, Static], tuple[Any, Any]] = {}


def _programs(form: FunctionalEnv, static: Static) -> tuple[Any, Any]:
    """The jitted chunk ``(lanes, tasks, n) -> lanes`` and evaluation
    ``(actors, tasks, keys) -> (means, steps, keys, non-finite)``, compiled once per process
    for each signature: forms of one signature share their functions, so the first one's
    serve all."""
    key = (form.signature, static)
    if key not in _PROGRAMS:
        _PROGRAMS[key] = _compile(form, static)
    return _PROGRAMS[key]


def _compile(form: FunctionalEnv, static: Static) -> tuple[Any, Any]:
    def chunk(lanes: Lane, tasks: Task, n: jax.Array) -> Lane:
        step = jax.vmap(functools.partial(_lane_step, form=form, static=static))
        return jax.lax.fori_loop(0, n, lambda _, ls: step(ls, tasks), lanes)

    evaluate = jax.vmap(functools.partial(_evaluate_lane, form=form, static=static))
    return jax.jit(chunk, donate_argnums=0), jax.jit(evaluate)


# -- the host side ---------------------------------------------------------------------------
@dataclass
class _Pending:
    """The evaluation the device computed for one member, until its callback takes it."""

    value: tuple[float, int] | None = None

    def take(self) -> tuple[float, int]:
        if self.value is None:
            raise RuntimeError("evaluation asked for outside an evaluation step")
        value, self.value = self.value, None
        return value


@dataclass(kw_only=True)
class _Member(HostMember):
    """One attempt on the device (host side): no gym training environment, the functional
    form is stepped on the device."""

    form: FunctionalEnv
    simulator: str
    header: PolicyHeader
    eval_key: Any
    pending: _Pending


def _ring(capacity: int, obs_dim: int, act_dim: int) -> Ring:
    return Ring(
        jnp.zeros((capacity, obs_dim), jnp.float32),
        jnp.zeros((capacity, act_dim), jnp.float32),
        jnp.zeros(capacity, jnp.float32),
        jnp.zeros((capacity, obs_dim), jnp.float32),
        jnp.zeros(capacity, jnp.float32),
        jnp.zeros((), jnp.int32),
        jnp.zeros((), jnp.int32),
    )


class _Group:
    """``lanes`` members' device state (unused lanes: copies of the first, inactive)."""

    def __init__(
        self, members: list[_Member], lanes: int, static: Static, capacity: int, starts: list[int]
    ) -> None:
        self.members = members
        filled = members + [members[0]] * (lanes - len(members))
        form = members[0].form
        self.chunk, self.evaluate = _programs(form, static)
        self.lane_of = {m.index: lane for lane, m in enumerate(members)}
        self.tasks = stack_tree([_task(m) for m in filled])
        lane_list = []
        for i, m in enumerate(filled):
            key = jax.random.fold_in(jax.random.PRNGKey(m.spec.seed), 1)
            key, k_reset = jax.random.split(key)
            env, obs = m.form.reset(m.form.params, k_reset)
            obs = jnp.asarray(obs, jnp.float32)
            if i < len(members) and not bool(jnp.all(jnp.isfinite(obs))):
                raise _non_finite(m, "reset")
            start = starts[i] if i < len(members) else 0
            lane_list.append(
                Lane(
                    member=jax.tree.map(jnp.asarray, m.state),
                    env=env,
                    obs=obs,
                    action=actor_forward(jax.tree.map(jnp.asarray, m.state.actor), obs),
                    episode=jnp.zeros((), jnp.int32),
                    t=jnp.zeros((), jnp.int32),
                    starts=jnp.asarray(start, jnp.int32),
                    key=key,
                    ring=_ring(capacity, obs.shape[0], len(m.header.action_low)),
                    active=jnp.asarray(i < len(members)),
                    bad=jnp.asarray(-1, jnp.int32),
                )
            )
        # committed to the device, as the programs' outputs are: a mix of uncommitted inputs
        # (first call) and committed ones (every later call) compiles each program twice
        self.tasks = _commit(self.tasks)
        self.lanes = _commit(stack_tree(lane_list))
        self.eval_keys = _commit(stack_tree([m.eval_key for m in filled]))

    def run(self, n: int) -> None:
        """Dispatch ``n`` more steps of every lane (JAX runs them asynchronously)."""
        self.lanes = self.chunk(self.lanes, self.tasks, jnp.asarray(n, jnp.int32))

    def check_finite(self) -> None:
        """Raise :class:`NonFiniteObservation` (as the CPU path's ``FiniteEnv``) for the first
        member whose environment gave a non-finite observation or reward (waits for the
        chunk)."""
        bad = np.asarray(self.lanes.bad)
        for m in self.members:
            at = int(bad[self.lane_of[m.index]])
            if at >= 0:
                raise _non_finite(m, f"training timestep {at}")

    def evaluate_now(self, which: list[_Member], t: int) -> None:
        """Evaluate every lane at training timestep ``t``; hand ``which`` their results and
        advance their streams."""
        means, steps, keys, bad = self.evaluate(self.lanes.member.actor, self.tasks, self.eval_keys)
        means, steps, bad = np.asarray(means), np.asarray(steps), np.asarray(bad)
        for m in which:
            lane = self.lane_of[m.index]
            if bad[lane]:
                raise _non_finite(m, f"an evaluation at training timestep {t}")
            m.pending.value = (float(means[lane]), int(steps[lane]))
            self.eval_keys = self.eval_keys.at[lane].set(keys[lane])

    def finish(self, m: _Member) -> None:
        lane = self.lane_of[m.index]
        m.state = unstack(self.lanes.member, lane)
        self.lanes = self.lanes._replace(active=self.lanes.active.at[lane].set(False))


def _non_finite(m: _Member, where: str) -> NonFiniteObservation:
    return NonFiniteObservation(
        f"simulator '{m.simulator}' gave a non-finite observation or reward on task "
        f"{m.spec.task.label} at {where} (on device)"
    )


def _task(m: _Member) -> Task:
    low = jnp.asarray(m.header.action_low, jnp.float32)
    return Task(m.form.params, low, jnp.asarray(m.header.action_high, jnp.float32))


def _commit(tree: Any) -> Any:
    """``tree``'s arrays placed on (committed to) the default device."""
    return jax.device_put(tree, jax.devices()[0])


def stack_tree(items: list[Any]) -> Any:
    """Items stacked along a new leading axis, as strongly typed arrays: a weakly typed input
    would come back strongly typed from the loop and compile the program a second time."""
    return jax.tree.map(
        lambda *xs: jnp.array(
            jnp.stack([jnp.asarray(x) for x in xs]), dtype=jnp.result_type(xs[0])
        ),
        *items,
    )


def _open(
    index: int,
    spec: AttemptSpec,
    offered: Offered,
    context: AttemptContext,
    options: Mapping[str, Any],
    program: Program,
) -> _Member:
    form, space = offered.form, offered.space
    obs_dim, act_dim = int(form.observation_size), int(form.action_size)
    arch = program.hyper.actor_arch
    state = build_state(program, spec, obs_dim, act_dim, arch)
    pending = _Pending()
    callback = member_callback(options, spec, context, evaluator=pending.take)
    callback.model = _Clock()
    return _Member(
        index=index,
        spec=spec,
        context=context,
        callback=callback,
        state=state,
        form=form,
        simulator=offered.simulator,
        header=PolicyHeader(
            algorithm=program.hyper.algorithm,
            obs_dim=obs_dim,
            act_dim=act_dim,
            net_arch=arch,
            action_low=tuple(float(v) for v in np.asarray(space.low).reshape(-1)),
            action_high=tuple(float(v) for v in np.asarray(space.high).reshape(-1)),
            task=dict(spec.task.params),
        ),
        eval_key=jax.random.PRNGKey(eval_seed(spec.seed)),
        pending=pending,
    )


class _Clock:
    """The callback's ``model``: only its timestep count is read."""

    num_timesteps = 0


def _members(
    options: Mapping[str, Any],
    specs: Sequence[AttemptSpec],
    forms: Sequence[Offered],
    contexts: Sequence[AttemptContext],
) -> list[_Member]:
    program = Program.of(hyper_of(options), int(options["lanes"]))
    return [
        _open(i, spec, offered, ctx, options, program)
        for i, (spec, offered, ctx) in enumerate(zip(specs, forms, contexts, strict=True))
    ]


def _static(options: Mapping[str, Any], members: list[_Member]) -> Static:
    return Static(
        hyper=hyper_of(options),
        noise_std=float(options["noise_std"]),
        episode_steps=int(members[0].form.episode_steps),
        episodes=int(options["eval_episodes"]),
    )


def train_on_device(
    options: Mapping[str, Any],
    specs: Sequence[AttemptSpec],
    forms: Sequence[Offered],
    contexts: Sequence[AttemptContext],
) -> Iterator[tuple[int, AttemptOutcome]]:
    """Train ``specs`` together on the device; yield ``(index, outcome)`` as each finishes."""
    lanes = int(options["lanes"])
    members = _members(options, specs, forms, contexts)
    static = _static(options, members)
    capacity = _capacity(int(options["buffer_size"]), max(s.budget for s in specs))
    starts = [0 if m.transfer else int(options["learning_starts"]) for m in members]
    groups = [
        _Group(members[g : g + lanes], lanes, static, capacity, starts[g : g + lanes])
        for g in range(0, len(members), lanes)
    ]
    yield from _run(groups, options)


def first_evaluation_on_device(
    options: Mapping[str, Any], spec: AttemptSpec, form: Offered
) -> tuple[float, int]:
    """The evaluation an attempt on ``spec`` runs at t = 0 on the device, alone: zero-shot
    screening's (mean return, environment steps)."""
    members = list(_members(options, [spec], [form], [_Silent()]))
    group = _Group(members, int(options["lanes"]), _static(options, members), 1, [0])
    group.evaluate_now(members, 0)
    return members[0].pending.take()


class _Silent:
    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        pass

    def cancelled(self) -> bool:
        return False


def _capacity(buffer_size: int, budget: int) -> int:
    """The ring's length: ``buffer_size``, or less when no member can fill it -- the budget
    rounded up to a power of two, so that budgets of one order share a compiled program."""
    return min(buffer_size, 1 << max(0, budget - 1).bit_length())


def _finished(m: _Member, options: Mapping[str, Any]) -> tuple[int, AttemptOutcome]:
    outcome = member_outcome(m, options, m.header)
    info = {**outcome.info, "backend": "jax-on-device"}
    return m.index, dataclasses.replace(outcome, info=info)


def _prior_evaluations(groups: list[_Group], options: Mapping[str, Any]) -> set[int]:
    """On transfer (``evaluate_prior``): the prior's t = 0 evaluation; the members it solves."""
    done = set()
    for g in groups:
        which = [m for m in g.members if m.transfer and options["evaluate_prior"]]
        if not which:
            continue
        g.evaluate_now(which, 0)
        for m in which:
            mean, steps = m.pending.take()
            m.first, m.first_steps = (0, mean), steps
            m.context.report(0, mean)
            if mean >= m.spec.threshold:
                done.add(m.index)
    return done


def _run(groups: list[_Group], options: Mapping[str, Any]) -> Iterator[tuple[int, AttemptOutcome]]:
    done = _prior_evaluations(groups, options)
    for g in groups:
        for m in list(g.members):
            if m.index in done:
                g.finish(m)
                yield _finished(m, options)
    eval_every, report_every = int(options["eval_every"]), int(options["report_every"])
    t = 0
    while True:
        running = [(g, m) for g in groups for m in g.members if m.index not in done]
        if not running:
            return
        budget = min(m.spec.budget for _, m in running)
        target = min(budget, _next(t, eval_every), _next(t, report_every))
        stepping = list({id(g): g for g, _ in running}.values())
        for g in stepping:  # every group's chunk dispatched before any is waited for
            g.run(target - t)
        for g in stepping:
            g.check_finite()
        t = target
        for g in {id(g): g for g, _ in running}.values():
            which = [
                m
                for m in g.members
                if m.index not in done and (t % eval_every == 0 or t >= m.spec.budget)
            ]
            if which:
                g.evaluate_now(which, t)
        for g, m in running:
            m.callback.model.num_timesteps = t
            if m.callback._on_step():
                continue
            done.add(m.index)
            g.finish(m)
            yield _finished(m, options)


def _next(t: int, every: int) -> int:
    return (t // every + 1) * every
