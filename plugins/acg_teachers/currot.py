"""CURROT (P. Klink, H. Yang, C. D'Eramo, J. Peters, J. Pajarinen, *Curriculum Reinforcement
Learning via Constrained Optimal Transport*, ICML 2022), after its reference implementation,
psclklnk/currot (``deep_sprl/teachers/spl/currot.py``, ``wasserstein_interpolation.py``, the
main branch's sampling-based version), and as an acg curriculum (``currot``; docs/teachers.md).

The curriculum is a set of particles (tasks). Every ``episodes_per_update`` episodes the
particles move towards samples of the target distribution, each by at most ``sqrt(epsilon)``,
to the point nearest its share of the target where a kernel regression of the returns
predicts at least ``perf_lb``. Episodes are drawn from the particles. The teacher works on the
box mapped onto ``[0, 1]^d`` (so ``epsilon`` and every distance are in shares of the widths).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from acg_core.errors import OptionError
from acg_core.interfaces import CurriculumSetup
from acg_core.task import Task, TaskSpace
from acg_core.validate import integer, number

from .points import PointCurriculum
from .transport import KernelRegression, SuccessBuffer, assign, sliced_wasserstein_step

__all__ = ["CURROT", "EPSILON", "CURROTCurriculum", "CURROTState"]

#: the point mass's ``METRIC_EPS = 0.5`` on its 8-wide first dimension, on the unit box
EPSILON = 0.5 / 8**2
#: candidates tried per particle and update
CANDIDATES = 100
#: target tasks drawn once, from which every update draws its target samples
TARGET_POOL = 1000


@dataclass
class CURROTState:
    """Where CURROT got to, for the record (JSON through :meth:`to_json`).

    :param episodes: episodes heard.
    :param updates: distribution updates made (the particles moved).
    :param skipped: updates skipped because the particles' predicted mean return was below
        ``perf_lb`` (``wait_until_threshold``).
    :param threshold_reached: the mean predicted return reached ``perf_lb`` once.
    :param mean_performance: the predicted mean return of the particles at the latest update.
    :param buffer_size: tasks in the success buffer.
    :param buffer_full_of_successes: the success buffer's median return exceeded ``perf_lb``.
    :param particle_mean: the particles' mean, in the box's units.
    :param particle_std: their standard deviation per dimension.
    :param target_distance: the particles' mean Euclidean distance to the target task.
    """

    episodes: int = 0
    updates: int = 0
    skipped: int = 0
    threshold_reached: bool = False
    mean_performance: float | None = None
    buffer_size: int = 0
    buffer_full_of_successes: bool = False
    particle_mean: list[float] = field(default_factory=list)
    particle_std: list[float] = field(default_factory=list)
    target_distance: float = 0.0

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class CURROT:
    """The teacher, on a box of task parameters (knows nothing of acg's tasks).

    :param low: the box's lower bounds, one per dimension.
    :param high: its upper bounds.
    :param initial_samples: ``(n, d)``: the initial particles (``n`` particles), in the box.
    :param target_samples: ``(m, d)``: samples of the target distribution; every update draws
        ``n`` of them (with replacement).
    :param perf_lb: the return the particles' tasks must keep (the performance constraint; also
        the success buffer's ``delta``).
    :param epsilon: the step: a particle moves at most ``sqrt(epsilon)`` per update, on the box
        mapped onto ``[0, 1]^d``.
    :param seed: seeds every random choice.
    :param episodes_per_update: episodes between two updates (fewer than ``n``).
    :param wait_until_threshold: do not move the particles until their predicted mean return
        reaches ``perf_lb`` (the point mass's setting).
    """

    def __init__(
        self,
        low: Sequence[float],
        high: Sequence[float],
        initial_samples: np.ndarray,
        target_samples: np.ndarray,
        perf_lb: float,
        epsilon: float,
        seed: int,
        episodes_per_update: int = 20,
        wait_until_threshold: bool = True,
    ) -> None:
        self.low, self.high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        self.width = np.where(self.high > self.low, self.high - self.low, 1.0)
        self.particles = self._unit(np.asarray(initial_samples, dtype=float))
        self.targets = self._unit(np.asarray(target_samples, dtype=float))
        self.n, dim = self.particles.shape
        self.perf_lb = float(perf_lb)
        self.epsilon = float(epsilon)
        self.episodes_per_update = episodes_per_update
        self.wait_until_threshold = wait_until_threshold
        self.rng = np.random.default_rng(seed)
        self.buffer = SuccessBuffer(self.perf_lb, self.n, self.epsilon, dim)
        self.fail_tasks = np.zeros((0, dim))
        self.fail_returns = np.zeros(0)
        self.batch: list[tuple[np.ndarray, float]] = []
        self._state = CURROTState()

    def _unit(self, x: np.ndarray) -> np.ndarray:
        return np.clip((x - self.low) / self.width, 0.0, 1.0)

    def sample(self) -> np.ndarray:
        """A particle, with uniform noise of a thousandth of the width, clipped to the box."""
        p = self.particles[self.rng.integers(self.n)]
        p = np.clip(p + self.rng.uniform(-1e-3, 1e-3, size=p.shape), 0.0, 1.0)
        return np.asarray(self.low + p * self.width)

    def update(self, task: Sequence[float] | np.ndarray, episode_return: float) -> None:
        """Hears one episode; every ``episodes_per_update`` episodes, updates."""
        self._state.episodes += 1
        self.batch.append((self._unit(np.asarray(task, dtype=float)), float(episode_return)))
        if len(self.batch) >= self.episodes_per_update:
            tasks = np.stack([t for t, _ in self.batch])
            returns = np.array([r for _, r in self.batch])
            self.batch = []
            self._update(tasks, returns)

    def _update(self, tasks: np.ndarray, returns: np.ndarray) -> None:
        failed = self.buffer.update(tasks, returns, self._draw_targets())
        if self._state.threshold_reached:
            self.fail_tasks = np.concatenate((self.fail_tasks, tasks[failed]))[-self.n :]
            self.fail_returns = np.concatenate((self.fail_returns, returns[failed]))[-self.n :]
        model = KernelRegression(
            np.concatenate((self.fail_tasks, self.buffer.tasks)),
            np.concatenate((self.fail_returns, self.buffer.returns)),
            0.3 * np.sqrt(self.epsilon),
        )
        mean_perf = float(np.mean(model(self.particles)))
        self._state.mean_performance = mean_perf
        if self._state.threshold_reached or mean_perf >= self.perf_lb:
            self._state.threshold_reached = True
        elif self.wait_until_threshold:
            self._state.skipped += 1
            return
        self._move(model, self.buffer.proposals(self.rng))
        self._state.updates += 1

    def _draw_targets(self) -> np.ndarray:
        return self.targets[self.rng.integers(self.targets.shape[0], size=self.n)]

    def _move(self, model: KernelRegression, proposals: np.ndarray) -> None:
        start = self.particles.copy()
        ok = model(start) >= self.perf_lb
        if not np.all(ok):  # failing particles jump to the nearest proposals (an assignment)
            valid = model(proposals) >= self.perf_lb
            if np.sum(valid) >= np.sum(~ok):
                proposals, valid = proposals[valid], valid[valid]
            rows, cols = assign(start[~ok], proposals)
            failing = np.flatnonzero(~ok)[rows]
            start[failing], ok[failing] = proposals[cols], valid[cols]
        goals = start + sliced_wasserstein_step(start, self._draw_targets(), self.rng)
        cand = self._candidates(start, goals, ok)
        perf = model(cand)
        dist = np.linalg.norm(cand - goals[:, None, :], axis=-1)
        feasible = perf > self.perf_lb
        dist[~feasible] = np.inf
        best = np.where(np.any(feasible, axis=1), np.argmin(dist, axis=1), np.argmax(perf, axis=1))
        self.particles = cand[np.arange(self.n), best]

    def _candidates(self, start: np.ndarray, goals: np.ndarray, half: np.ndarray) -> np.ndarray:
        """``CANDIDATES`` points per particle, uniform in the ball of radius
        ``min(sqrt(epsilon), distance to its goal)``; for a particle that keeps ``perf_lb``, the
        half of it towards the goal (a point behind is mirrored)."""
        dim = start.shape[1]
        noise = self.rng.normal(size=(CANDIDATES, dim))
        noise /= np.linalg.norm(noise, axis=1, keepdims=True)
        noise *= self.rng.uniform(size=(CANDIDATES, 1)) ** (1.0 / dim)
        d = goals - start
        norm = np.linalg.norm(d, axis=1)
        unit = d / np.where(norm > 0, norm, 1.0)[:, None]
        proj = unit @ noise.T  # (n, candidates)
        mirrored = noise[None] - 2 * np.minimum(proj, 0.0)[..., None] * unit[:, None, :]
        moves = np.where(half[:, None, None], mirrored, noise[None])
        scale = np.minimum(np.sqrt(self.epsilon), norm)[:, None, None]
        return np.clip(start[:, None, :] + scale * moves, 0.0, 1.0)

    def state(self) -> CURROTState:
        """The teacher's state, particles in the box's units."""
        s = self._state
        s.buffer_size = int(self.buffer.returns.shape[0])
        s.buffer_full_of_successes = self.buffer.delta_reached
        raw = self.low + self.particles * self.width
        s.particle_mean = [float(v) for v in raw.mean(axis=0)]
        s.particle_std = [float(v) for v in raw.std(axis=0)]
        target = self.low + self.targets.mean(axis=0) * self.width
        s.target_distance = float(np.mean(np.linalg.norm(raw - target, axis=1)))
        return CURROTState(**asdict(s))


def _fraction(key: str, value: Any, dims: int | None = None) -> list[float] | float:
    """A share of the width: a number >= 0, or a list of them, one per dimension."""
    accepted = "a number >= 0 (a share of each dimension's width) or a list of them"
    if isinstance(value, (list, tuple)):
        out = [number(key, v, accepted=accepted, low=0.0) for v in value]
        if not out or (dims is not None and len(out) != dims):
            raise OptionError(
                f"needs one value per dimension ({dims})", key=key, value=value, accepted=accepted
            )
        return out
    return number(key, value, accepted=accepted, low=0.0)


INITIALS = ("uniform", "initial")


class CURROTCurriculum(PointCurriculum):
    """CURROT (Klink et al., ICML 2022): particles (tasks) moved towards the target task by
    constrained optimal transport, each step at most ``sqrt(epsilon)`` and only where a kernel
    regression of the returns predicts at least ``perf_lb``; every episode plays a particle.
    On a box, any point; on a grid, each point snapped to the nearest task. Seeded from the
    attempt's seed.

    :param perf_lb: the performance constraint; default ``None``: acg's solve threshold
        (``setup.threshold``), as the reference uses its ``DELTA``.
    :param epsilon: the step (reference ``METRIC_EPS``), on the box mapped onto ``[0, 1]^d``:
        default the point mass's 0.5 over its 8-wide dimension, ``0.5 / 64``.
    :param n_samples: particles (the point mass's 100).
    :param episodes_per_update: episodes between updates (the point mass's ``EP_PER_UPDATE``,
        20); fewer than ``n_samples``.
    :param wait_until_threshold: do not move before the particles' predicted mean return
        reaches ``perf_lb`` (the point mass's ``True``).
    :param target_std: the target distribution: a Gaussian around the target task with this
        standard deviation, as a share of each dimension's width (a number or one per
        dimension), clipped to the box; 0: the target task itself. Default 0.00125, the point
        mass's standard deviation 0.01 over its 8-wide dimension.
    :param initial: ``"uniform"`` (the initial particles uniform over the box, as the point
        mass) or ``"initial"`` (Gaussian around the initial task, ``initial_std``).
    :param initial_std: with ``initial = "initial"``, the standard deviation as a share of
        each width (a number or one per dimension); default 0.05 (acg's choice).
    """

    label = "CURROT"
    state_key = "currot"

    def __init__(
        self,
        perf_lb: float | None = None,
        epsilon: float = EPSILON,
        n_samples: int = 100,
        episodes_per_update: int = 20,
        wait_until_threshold: bool = True,
        target_std: float | Sequence[float] = 0.00125,
        initial: str = "uniform",
        initial_std: float | Sequence[float] = 0.05,
    ) -> None:
        if perf_lb is not None:
            perf_lb = number("perf_lb", perf_lb, accepted="a finite number (a return)")
        eps = number("epsilon", epsilon, accepted="a number > 0, at most 1", low=0.0, high=1.0)
        if eps <= 0:
            raise OptionError("must be > 0", key="epsilon", value=epsilon, accepted="(0, 1]")
        n = integer("n_samples", n_samples, accepted="an integer >= 2", low=2)
        per = integer(
            "episodes_per_update",
            episodes_per_update,
            low=1,
            high=n - 1,
            accepted=f"an integer from 1 to n_samples - 1 ({n - 1})",
        )
        if not isinstance(wait_until_threshold, bool):
            raise OptionError(
                "must be true or false",
                key="wait_until_threshold",
                value=wait_until_threshold,
                accepted="true, false",
            )
        if initial not in INITIALS:
            raise OptionError(
                "unknown initial distribution",
                key="initial",
                value=initial,
                accepted=", ".join(INITIALS),
            )
        self.options: dict[str, Any] = {
            "perf_lb": perf_lb,
            "epsilon": eps,
            "n_samples": n,
            "episodes_per_update": per,
            "wait_until_threshold": wait_until_threshold,
            "target_std": _fraction("target_std", target_std),
            "initial": initial,
            "initial_std": _fraction("initial_std", initial_std),
        }

    def check(self, space: TaskSpace) -> None:
        for key in ("target_std", "initial_std"):
            _fraction(key, self.options[key], len(space.dimensions))

    def _around(
        self, rng: np.random.Generator, centre: Task, key: str, n: int, box: tuple
    ) -> np.ndarray:
        low, high = np.asarray(box[0], dtype=float), np.asarray(box[1], dtype=float)
        std = np.asarray(self.options[key], dtype=float) * (high - low)
        points = np.asarray(centre.values, dtype=float) + rng.normal(size=(n, low.size)) * std
        return np.clip(points, low, high)

    def _make_teacher(self, setup: CurriculumSetup, low: list[float], high: list[float]) -> CURROT:
        self.check(setup.space)
        space = setup.box if setup.box is not None else setup.space
        box = (low, high)
        rng = np.random.default_rng([setup.seed, 1])  # the distributions; the teacher: seed
        n = self.options["n_samples"]
        if self.options["initial"] == "uniform":
            initial = rng.uniform(box[0], box[1], size=(n, len(box[0])))
        else:
            initial = self._around(rng, space.initial, "initial_std", n, box)
        target = self._around(rng, space.target, "target_std", TARGET_POOL, box)
        perf_lb = self.options["perf_lb"]
        return CURROT(
            box[0],
            box[1],
            initial,
            target,
            setup.threshold if perf_lb is None else perf_lb,
            self.options["epsilon"],
            setup.seed,
            episodes_per_update=self.options["episodes_per_update"],
            wait_until_threshold=self.options["wait_until_threshold"],
        )
