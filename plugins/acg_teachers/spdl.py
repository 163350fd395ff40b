"""SPDL, self-paced deep RL (P. Klink, C. D'Eramo, J. Peters, J. Pajarinen, *Self-Paced Deep
Reinforcement Learning*, NeurIPS 2020, arXiv:2004.11812) as an acg curriculum (``spdl``;
docs/teachers.md).

Tasks are drawn from a Gaussian context distribution ``ν``. Every ``episodes_per_update``
episodes, ``ν`` is updated from those episodes' contexts and performance estimates ``v``:

- while the expected performance ``J(ν) = mean(ν(c) / ν_old(c) · v)`` (importance-weighted from
  the episodes drawn from ``ν_old``) has never reached ``perf_lb``: maximise ``J(ν)`` subject to
  ``KL(ν_old ‖ ν) ≤ max_kl``;
- from then on: minimise ``KL(ν ‖ μ)`` to the target distribution ``μ`` subject to
  ``KL(ν_old ‖ ν) ≤ max_kl`` and ``J(ν) ≥ perf_lb``;
- while ``KL(ν ‖ μ) > kl_threshold`` the Cholesky factor's diagonal is bounded below by
  ``std_lower_bound``; a result is kept only when it improves the objective (and, in the second
  phase, does not leave ``J`` below 95 % of ``perf_lb`` when it was there before).

That is the reference's ``SelfPacedTeacherV2`` (``psclklnk/currot``,
``deep_sprl/teachers/spl/self_paced_teacher_v2.py``), solved with ``scipy.optimize.minimize``
and ``trust-constr`` as there. The performance estimates are the episodes' returns, as the
reference's ``SelfPacedWrapper`` gives its teacher (it passes the episodes' returns, not the
learner's value estimates). Differences: the target ``μ`` is a Gaussian, so ``KL(ν ‖ μ)`` is
exact where the reference estimates it from samples (its targets may be mixtures); the
returns are undiscounted (the reference's ``use_undiscounted_reward=True``; its default
discounts them); gradients are finite differences (the reference's come from torch).
Everything works in the unit box (KL divergences do not change under that rescaling).

:class:`SelfPaced` knows nothing of acg's tasks; :class:`SPDLCurriculum` is the acg face.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from acg_core.errors import OptionError
from acg_core.interfaces import CurriculumSetup, Episode, ValueFunction
from acg_core.validate import integer, number

from .gradient import require_scipy
from .points import PointCurriculum

__all__ = ["SPDLCurriculum", "SelfPaced", "SelfPacedState", "gaussian_kl"]

#: the optimisers offered, with their settings: SLSQP (the default: about 4 times faster per
#: update than trust-constr here) and the reference's trust-constr, with the reference's tolerances
OPTIONS: dict[str, dict[str, float]] = {
    "SLSQP": {"ftol": 1e-6, "maxiter": 200},
    "trust-constr": {"gtol": 1e-4, "xtol": 1e-6},
}
METHODS = tuple(OPTIONS)
#: what estimates an episode's performance (SPDLCurriculum's ``performance``)
PERFORMANCE = ("returns", "values")
#: the range of the Cholesky factor's diagonal the optimiser may use (unit box)
_MIN_STD, _MAX_STD = 1e-6, 10.0
#: how far past ``max_kl`` a result may land and be kept (SLSQP's tolerance)
_KL_SLACK = 1e-3
#: rejection-sampling tries before the reference's fallback
_SAMPLE_TRIES = 100


def gaussian_kl(m0: np.ndarray, s0: np.ndarray, m1: np.ndarray, s1: np.ndarray) -> float:
    """``KL(N(m0, s0) ‖ N(m1, s1))`` (means and covariance matrices)."""
    d = len(m0)
    inv = np.linalg.inv(s1)
    diff = m1 - m0
    _, logdet0 = np.linalg.slogdet(s0)
    _, logdet1 = np.linalg.slogdet(s1)
    return 0.5 * float(np.trace(inv @ s0) + diff @ inv @ diff - d + logdet1 - logdet0)


class _Gaussian:
    """A Gaussian by its weights: the mean, the log of the Cholesky factor's diagonal, then
    the factor's entries below the diagonal (row by row)."""

    def __init__(self, dims: int) -> None:
        self.dims = dims
        self.below = np.tril_indices(dims, -1)

    def weights(self, mean: np.ndarray, chol: np.ndarray) -> np.ndarray:
        return np.concatenate([mean, np.log(np.diag(chol)), chol[self.below]])

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = self.dims
        chol = np.diag(np.exp(x[d : 2 * d]))
        chol[self.below] = x[2 * d :]
        return x[:d], chol

    def log_pdf(self, x: np.ndarray, points: np.ndarray) -> np.ndarray:
        mean, chol = self.unpack(x)
        z = np.linalg.solve(chol, (points - mean).T)
        logdet = float(np.sum(x[self.dims : 2 * self.dims]))
        return -0.5 * np.sum(z * z, axis=0) - logdet - 0.5 * self.dims * np.log(2 * np.pi)

    def kl(self, x0: np.ndarray, x1: np.ndarray) -> float:
        """``KL(ν(x0) ‖ ν(x1))`` from the Cholesky factors (no matrix is inverted)."""
        from scipy.linalg import solve_triangular

        (m0, c0), (m1, c1) = self.unpack(x0), self.unpack(x1)
        d = self.dims
        with np.errstate(all="ignore"):
            ratio = solve_triangular(c1, c0, lower=True, check_finite=False)
            shift = solve_triangular(c1, m1 - m0, lower=True, check_finite=False)
        logdet = 2.0 * float(np.sum(x1[d : 2 * d]) - np.sum(x0[d : 2 * d]))
        kl = 0.5 * (float(np.sum(ratio * ratio) + np.sum(shift * shift)) - d + logdet)
        return kl if np.isfinite(kl) else float(np.finfo(float).max)


@dataclass
class SelfPacedState:
    """Where SPDL got to (JSON via :meth:`to_json`), in the box's units.

    :param episodes: episodes heard.
    :param updates: distribution updates tried; ``accepted`` of them kept.
    :param perf_lb_reached: whether the expected performance has reached ``perf_lb`` (the
        second phase: towards the target).
    :param mean: the context distribution's mean; ``std`` its standard deviations.
    :param target_kl: ``KL(ν ‖ μ)``.
    :param expected_performance: ``J`` of the last update's result (``None`` before one).
    :param means: the mean after every update.
    """

    episodes: int = 0
    updates: int = 0
    accepted: int = 0
    perf_lb_reached: bool = False
    mean: list[float] = field(default_factory=list)
    std: list[float] = field(default_factory=list)
    target_kl: float = 0.0
    expected_performance: float | None = None
    means: list[list[float]] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class SelfPaced:
    """SPDL's teacher over the box ``[low, high]``: a Gaussian context distribution from
    ``initial`` towards a Gaussian target at ``target``. Standard deviations are shares of the
    box's width per dimension; defaults are the reference's point-mass experiment's
    (``point_mass_2d_experiment.py``), whose box is 8 by 7.5 wide.

    :param perf_lb: the performance the distribution must keep (``DELTA``, 4.0 there).
    :param initial_std: the initial standard deviation (0.25: 2 of 8, 1.875 of 7.5).
    :param target_std: the target's (0.00125: its variance 1e-4 in the box 8 wide).
    :param max_kl: ``KL(ν_old ‖ ν)`` allowed per update (``KL_EPS`` 0.25).
    :param std_lower_bound: the lower bound on the Cholesky factor's diagonal while far from
        the target (``STD_LOWER_BOUND`` 0.2 of 8, 0.1875 of 7.5: 0.025).
    :param kl_threshold: ``KL(ν ‖ μ)`` above which that bound holds (``KL_THRESHOLD`` 8000).
    :param episodes_per_update: episodes between two updates, each update using those
        (``EP_PER_UPDATE`` 20).
    :param method: ``scipy.optimize.minimize``'s method: ``"SLSQP"`` or the reference's
        ``"trust-constr"`` (:data:`OPTIONS`).
    :param seed: seeds the draws.
    """

    def __init__(
        self,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        initial: Sequence[float] | np.ndarray,
        target: Sequence[float] | np.ndarray,
        *,
        perf_lb: float,
        initial_std: float = 0.25,
        target_std: float = 0.00125,
        max_kl: float = 0.25,
        std_lower_bound: float = 0.025,
        kl_threshold: float = 8000.0,
        episodes_per_update: int = 20,
        method: str = "SLSQP",
        seed: int = 0,
    ) -> None:
        self.method = method
        self.low = np.asarray(low, dtype=float)
        self.high = np.asarray(high, dtype=float)
        self._width = np.where(self.high > self.low, self.high - self.low, 1.0)
        d = len(self.low)
        self._g = _Gaussian(d)
        self._x = self._g.weights(self._unit(initial), np.eye(d) * initial_std)
        self._target = self._g.weights(self._unit(target), np.eye(d) * target_std)
        self.perf_lb = float(perf_lb)
        self.max_kl = float(max_kl)
        self.std_lower_bound = float(std_lower_bound)
        self.kl_threshold = float(kl_threshold)
        self.episodes_per_update = int(episodes_per_update)
        self._rng = np.random.default_rng(seed)
        self._contexts: list[np.ndarray] = []
        self._values: list[float] = []
        self._state = SelfPacedState()
        self._record()

    def _unit(self, point: Sequence[float] | np.ndarray) -> np.ndarray:
        return (np.asarray(point, dtype=float) - self.low) / self._width

    def distribution(self) -> tuple[np.ndarray, np.ndarray]:
        """The context distribution's mean and covariance, in the box's units."""
        mean, chol = self._g.unpack(self._x)
        scale = np.diag(self._width)
        return self.low + self._width * mean, scale @ chol @ chol.T @ scale

    def sample(self) -> np.ndarray:
        """A context: drawn until one falls in the box (at most 100 tries); then, as the
        reference, uniform in the box when the mean is inside it, else the last draw clipped."""
        mean, chol = self._g.unpack(self._x)
        d = self._g.dims
        for _ in range(_SAMPLE_TRIES):
            point = mean + chol @ self._rng.standard_normal(d)
            if np.all(point >= 0.0) and np.all(point <= 1.0):
                break
        else:
            if np.all(mean >= 0.0) and np.all(mean <= 1.0):
                point = self._rng.uniform(0.0, 1.0, d)
            else:
                point = np.clip(point, 0.0, 1.0)
        return self.low + self._width * point

    def update(self, context: Sequence[float] | np.ndarray, value: float) -> None:
        """Hear an episode's context and performance; every ``episodes_per_update`` of them,
        update the distribution from those."""
        self._state.episodes += 1
        self._contexts.append(self._unit(context))
        self._values.append(float(value))
        if len(self._values) >= self.episodes_per_update:
            contexts, values = np.array(self._contexts), np.array(self._values)
            self._contexts, self._values = [], []
            self._update_distribution(contexts, values)

    def _update_distribution(self, contexts: np.ndarray, values: np.ndarray) -> None:
        import warnings

        from scipy.optimize import NonlinearConstraint, minimize

        g, old = self._g, self._x.copy()
        old_log_pdf = g.log_pdf(old, contexts)

        def perf(x: np.ndarray) -> float:
            return float(np.mean(np.exp(g.log_pdf(x, contexts) - old_log_pdf) * values))

        def target_kl(x: np.ndarray) -> float:
            return g.kl(x, self._target)

        constraints = [
            NonlinearConstraint(lambda x: g.kl(old, x), -np.inf, self.max_kl, keep_feasible=True)
        ]
        bounds = self._bounds(target_kl(old) > self.kl_threshold)
        x0 = np.clip(old, bounds.lb, bounds.ub)
        if self._state.perf_lb_reached or perf(x0) >= self.perf_lb:
            self._state.perf_lb_reached = True
            # scaled: SLSQP's first step is the objective's gradient, which for a narrow target
            # is in the hundreds of thousands (the optimum is the same)
            scale = 1.0 / max(abs(self.perf_lb), 1e-8)
            constraints.append(
                NonlinearConstraint(lambda x: scale * perf(x), scale * self.perf_lb, np.inf)
            )
            kl_scale = 1.0 / max(target_kl(x0), 1e-8)

            def objective(x: np.ndarray) -> float:
                return kl_scale * target_kl(x)
        else:
            p_scale = 1.0 / max(abs(perf(x0)), 1e-8)

            def objective(x: np.ndarray) -> float:
                return -p_scale * perf(x)

        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")  # trust-constr's delta_grad notes
            res = minimize(
                objective,
                x0,
                method=self.method,
                bounds=bounds,
                constraints=constraints,
                options=OPTIONS[self.method],
            )
        x = np.asarray(res.x, dtype=float)
        # SLSQP may end a little outside: kept only within the bounds and the KL bound
        in_bounds = bool(np.all(bounds.lb <= x) and np.all(x <= bounds.ub))
        kl_ok = g.kl(old, x) <= self.max_kl * (1.0 + _KL_SLACK)
        perf_ok = True
        if self._state.perf_lb_reached:
            low = 0.95 * self.perf_lb  # the reference's: no recovery from a loss below it
            perf_ok = not (perf(old) < low and perf(x) < low)
        self._state.updates += 1
        if perf_ok and in_bounds and kl_ok and objective(x) <= objective(old):
            self._x = x
            self._state.accepted += 1
        self._state.expected_performance = perf(self._x)
        self._record()

    def _bounds(self, std_bound: bool) -> Any:
        """The optimiser's bounds in the unit box: the mean within a box's width of the box,
        the Cholesky factor's diagonal in [1e-6, 10] (from ``std_lower_bound`` when
        ``std_bound``, the reference's bound), its other entries in [-10, 10]. The reference
        bounds only the diagonal, and only when ``std_bound``; these keep SLSQP's first steps
        (where the KL constraint's gradient is 0) from leaving the box for good."""
        from scipy.optimize import Bounds

        d = self._g.dims
        low = np.concatenate(
            [
                np.full(d, -1.0),
                np.full(d, np.log(_MIN_STD)),
                np.full_like(self._x[2 * d :], -_MAX_STD),
            ]
        )
        high = np.concatenate(
            [
                np.full(d, 2.0),
                np.full(d, np.log(_MAX_STD)),
                np.full_like(self._x[2 * d :], _MAX_STD),
            ]
        )
        if std_bound:
            low[d : 2 * d] = np.log(self.std_lower_bound)
        return Bounds(low, high)

    def _record(self) -> None:
        mean, cov = self.distribution()
        state = self._state
        state.mean = [float(v) for v in mean]
        state.std = [float(v) for v in np.sqrt(np.diag(cov))]
        state.target_kl = self._g.kl(self._x, self._target)
        if state.updates:
            state.means.append(list(state.mean))

    def state(self) -> SelfPacedState:
        """A copy of where it got to."""
        return SelfPacedState(**{k: v for k, v in asdict(self._state).items()})


def _positive(key: str, value: Any, accepted: str) -> float:
    checked = number(key, value, low=0.0, accepted=accepted)
    if checked <= 0.0:
        raise OptionError("must be > 0", key=key, value=value, accepted=accepted)
    return checked


def _share(key: str, value: Any) -> float:
    checked = number(key, value, high=1.0, accepted="a share of the box's width in (0, 1]")
    return _positive(key, checked, "a share of the box's width in (0, 1]")


class SPDLCurriculum(PointCurriculum):
    """SPDL (Klink et al., NeurIPS 2020): tasks from a Gaussian context distribution that
    first moves to where the episodes' returns reach ``perf_lb`` and then towards a narrow
    Gaussian at the target, keeping ``KL(ν_old ‖ ν) ≤ max_kl`` per update and the expected
    return at least ``perf_lb``; updated every ``episodes_per_update`` episodes from those
    episodes' tasks and returns. On a box a task is any point of the box; on a grid the grid's
    bounding box, each drawn point snapped to the nearest task (the update then weighs the
    snapped tasks). Seeded from the attempt's seed.

    The options are :class:`SelfPaced`'s, defaults from the reference's point-mass experiment
    (standard deviations as shares of the box's width per dimension), except:

    :param perf_lb: the expected return to reach and keep (default ``None``: acg's solve
        threshold, ``setup.threshold``).
    :param method: the optimiser: ``"SLSQP"`` (default) or ``"trust-constr"`` (the reference's;
        several times slower per update here, same results in the tests).
    :param performance: what estimates an episode's performance: ``"returns"`` (default: its
        return, as ``psclklnk/currot``'s ``SelfPacedWrapper`` gives it) or ``"values"``: the
        learner's value estimate of the episode's initial observation, read at each update for
        the update's episodes (SPDL's paper, through ``use_values``; the SB3 learners offer
        ``V(s)`` for PPO/A2C and ``Q(s, μ(s))`` for DDPG/TD3/SAC). Values are discounted, so
        ``perf_lb`` must then be given in their units; and they tell tasks apart only when the
        observation shows the task (e.g. ``context_in_observation``).
    """

    label = "SPDL"
    state_key = "spdl"

    def __init__(
        self,
        perf_lb: float | None = None,
        initial_std: float = 0.25,
        target_std: float = 0.00125,
        max_kl: float = 0.25,
        std_lower_bound: float = 0.025,
        kl_threshold: float = 8000.0,
        episodes_per_update: int = 20,
        method: str = "SLSQP",
        performance: str = "returns",
    ) -> None:
        require_scipy("spdl")
        if method not in METHODS:
            raise OptionError(
                "unknown optimiser", key="method", value=method, accepted=", ".join(METHODS)
            )
        if performance not in PERFORMANCE:
            raise OptionError(
                "unknown performance estimate",
                key="performance",
                value=performance,
                accepted=", ".join(PERFORMANCE),
            )
        if performance == "values" and perf_lb is None:
            raise OptionError(
                "value estimates are discounted: the solve threshold is no bound for them",
                key="perf_lb",
                value=perf_lb,
                accepted='a number in the value estimates\' units with performance = "values"',
            )
        #: the learner's value function hands its estimates (performance = "values")
        self.needs_values = performance == "values"
        self._values: ValueFunction | None = None
        self._pending: list[Episode] = []
        self.options: dict[str, Any] = {
            "perf_lb": None
            if perf_lb is None
            else number("perf_lb", perf_lb, accepted="a finite return"),
            "initial_std": _share("initial_std", initial_std),
            "target_std": _share("target_std", target_std),
            "max_kl": _positive("max_kl", max_kl, "a number > 0"),
            "std_lower_bound": _share("std_lower_bound", std_lower_bound),
            "kl_threshold": number("kl_threshold", kl_threshold, low=0.0, accepted="a number >= 0"),
            "episodes_per_update": integer(
                "episodes_per_update", episodes_per_update, low=2, accepted="an integer >= 2"
            ),
            "method": method,
            "performance": performance,
        }

    def _make_teacher(
        self, setup: CurriculumSetup, low: list[float], high: list[float]
    ) -> SelfPaced:
        options = dict(self.options)
        del options["performance"]  # the curriculum's: the teacher hears numbers either way
        if options["perf_lb"] is None:
            options["perf_lb"] = setup.threshold
        return SelfPaced(
            low,
            high,
            setup.space.initial.values,
            setup.space.target.values,
            seed=setup.seed,
            **options,
        )

    def use_values(self, values: ValueFunction) -> None:
        self._values = values

    def _feed(self, teacher: SelfPaced, episode: Episode) -> None:
        if not self.needs_values:
            super()._feed(teacher, episode)
            return
        self._pending.append(episode)
        if len(self._pending) < teacher.episodes_per_update:
            return
        if self._values is None:
            raise RuntimeError("spdl: performance = 'values' before use_values()")
        episodes, self._pending = self._pending, []
        estimates = self._values(np.stack([np.asarray(e.initial_observation) for e in episodes]))
        for e, v in zip(episodes, estimates, strict=True):
            teacher.update(np.asarray(e.task.values, dtype=float), float(v))
