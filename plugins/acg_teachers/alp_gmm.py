"""ALP-GMM (Portelas et al., CoRL 2019), independent of acg's task types: a teacher over a box
of task parameters that samples where the student's **absolute learning progress** is high.

Written from the paper and from the reference implementation's behaviour
(``flowersteam/teachDeepRL``, ``teachDRL/teachers/algos/alp_gmm.py``); the defaults are the
reference's (docs/teachers.md lists each and where it comes from):

1. **ALP of an episode** (:class:`ALPComputer`): its normalised return minus the return of the
   nearest earlier task in parameter space, in absolute value (0 until more than 5 earlier
   episodes exist).
2. **Fit**: every ``fit_rate`` episodes, Gaussian mixtures with ``k`` in ``min_k..max_k``
   components are fitted to the last ``fit_rate`` points ``[task, ALP]``; the one of lowest
   AIC (or BIC, AICc) is kept.
3. **Sample**: during the first ``fit_rate`` episodes (the bootstrap), and afterwards with
   probability ``random_task_ratio``, a task uniformly from the box; otherwise a component with
   probability proportional to its mean ALP, and a task from that Gaussian (its task
   dimensions), clipped to the box.

Differences from the reference, none of which changes its behaviour on ``[0, 1]^d``: tasks are
mapped to the unit box for the nearest-neighbour search and the mixture (so that dimensions in
different units weigh alike); among earlier tasks at the same distance the most recent is the
neighbour (ties happen only on a grid); the nearest neighbour is an exact search over every
earlier task (the reference's buffered KD-tree gives the same neighbour); one seeded
``numpy.random.Generator`` replaces numpy's global random state.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from acg_core.errors import OptionError, PluginError
from acg_core.validate import integer, number

__all__ = ["ALPGMM", "CRITERIA", "EXTRA", "ALPComputer", "ALPGMMState", "require_sklearn"]

#: how a mixture's number of components is chosen (lowest wins)
CRITERIA = ("aic", "bic", "aicc")
#: what to install for the mixtures (scikit-learn's GaussianMixture)
EXTRA = 'pip install "acg[teachers]" (scikit-learn)'
#: earlier episodes needed before an ALP is computed (the reference's ``len(knn) > 5``)
_MIN_HISTORY = 6


def require_sklearn(name: str = "alp-gmm") -> None:
    """Refuse to build ``name`` without scikit-learn, naming the extra."""
    try:
        import sklearn.mixture  # noqa: F401
    except ImportError:
        raise PluginError(
            f"curriculum '{name}' needs scikit-learn, which is not installed: {EXTRA}"
        ) from None


class ALPComputer:
    """Absolute learning progress from the nearest earlier task.

    :param dims: the number of task dimensions.
    :param max_size: keep only the latest ``max_size`` episodes as neighbours (default
        ``None``: all, as the reference's ``alp_max_size``).
    """

    def __init__(self, dims: int, max_size: int | None = None) -> None:
        self.dims = dims
        self.max_size = max_size
        self._tasks = np.empty((64, dims))
        self._rewards = np.empty(64)
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def compute(self, task: np.ndarray, reward: float) -> float:
        """The ALP of ``(task, reward)``, then remember them for later episodes."""
        alp = 0.0
        if self._n >= _MIN_HISTORY:
            d2 = np.sum((self._tasks[: self._n] - task) ** 2, axis=1)
            # the most recent of the nearest (argmin of the reversed array is the last minimum)
            nearest = self._n - 1 - int(np.argmin(d2[::-1]))
            alp = abs(reward - float(self._rewards[nearest]))
        self._add(task, reward)
        return alp

    def _add(self, task: np.ndarray, reward: float) -> None:
        if self.max_size is not None and self._n == self.max_size:
            self._tasks[: self._n - 1] = self._tasks[1 : self._n]
            self._rewards[: self._n - 1] = self._rewards[1 : self._n]
            self._n -= 1
        elif self._n == len(self._rewards):
            grow = len(self._rewards) * 2
            if self.max_size is not None:
                grow = min(grow, self.max_size)
            self._tasks = np.resize(self._tasks, (grow, self.dims))
            self._rewards = np.resize(self._rewards, grow)
        self._tasks[self._n] = task
        self._rewards[self._n] = reward
        self._n += 1


@dataclass
class ALPGMMState:
    """Where ALP-GMM got to, for the record (JSON through :meth:`to_json`).

    :param episodes: episodes heard.
    :param fits: mixtures fitted so far.
    :param fitted_at: the episode count at each fit.
    :param ks: the number of components chosen at each fit.
    :param random_samples: tasks drawn uniformly (bootstrap and ``random_task_ratio``).
    :param gmm_samples: tasks drawn from the mixture.
    :param last_alp: the ALP of the latest episode.
    :param mean_alp: mean ALP of the episodes the latest fit used (0 before any).
    :param weights: the current mixture's weights (empty before the first fit).
    :param means: its components' means, ``[task..., ALP]`` in the box's units.
    :param alps: its components' mean ALP (what sampling is proportional to).
    """

    episodes: int = 0
    fits: int = 0
    fitted_at: list[int] = field(default_factory=list)
    ks: list[int] = field(default_factory=list)
    random_samples: int = 0
    gmm_samples: int = 0
    last_alp: float = 0.0
    mean_alp: float = 0.0
    weights: list[float] = field(default_factory=list)
    means: list[list[float]] = field(default_factory=list)
    alps: list[float] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def _bounds(low: Sequence[float], high: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    lo = np.asarray(low, dtype=float).reshape(-1)
    hi = np.asarray(high, dtype=float).reshape(-1)
    if lo.size == 0 or lo.shape != hi.shape:
        raise OptionError(
            "low and high must be two non-empty lists of the same length",
            key="low",
            value=list(low),
            accepted="one lower and one upper bound per dimension",
        )
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
        raise OptionError(
            "every bound must be finite and low <= high",
            key="high",
            value=list(high),
            accepted="finite numbers, each >= its low",
        )
    return lo, hi


def check_reward_range(value: Any) -> tuple[float, float] | None:
    """``reward_range`` as ``(lo, hi)`` with ``lo < hi``, or ``None``."""
    if value is None:
        return None
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise OptionError(
            "must be two numbers", key="reward_range", value=value, accepted="[low, high]"
        )
    lo = number("reward_range", value[0], accepted="[low, high], finite numbers")
    hi = number("reward_range", value[1], accepted="[low, high], finite numbers")
    if not lo < hi:
        raise OptionError(
            "low must be below high", key="reward_range", value=value, accepted="[low, high]"
        )
    return lo, hi


class ALPGMM:
    """The ALP-GMM teacher over the box ``[low, high]``.

    :param low: the box's lower bound per dimension.
    :param high: its upper bound per dimension.
    :param seed: seeds every random choice (uniform tasks, component choice, Gaussian draws,
        the mixtures' initialisation).
    :param fit_rate: episodes between two fits, and the number of latest episodes each fit
        uses; also the bootstrap length (reference: 250).
    :param min_k: fewest components tried (reference: 2).
    :param max_k: most components tried, inclusive (reference: 10, ``np.arange(2, 11)``).
    :param random_task_ratio: after the bootstrap, the probability of a uniform task
        (reference: 0.2).
    :param nb_em_init: EM initialisations per fit, the best kept (reference: 1).
    :param criterion: ``"aic"`` (reference), ``"bic"`` or ``"aicc"`` (AIC with the small-sample
        penalty ``2p(p+1)/(n-p-1)``, ``p`` the mixture's free parameters).
    :param warm_start: start each fit from the previous one's parameters (reference: False).
    :param alp_max_size: neighbours kept for the ALP (reference: ``None``, all).
    :param reward_range: ``(lo, hi)``: rewards are mapped linearly onto [0, 1] and clipped, as
        the reference's controller does with ``np.interp(r, (-150, 350), (0, 1))`` for its
        walker; ``None`` (default): rewards are used as given (the toy space's are in [0, 1]).
    """

    def __init__(
        self,
        low: Sequence[float],
        high: Sequence[float],
        seed: int,
        *,
        fit_rate: int = 250,
        min_k: int = 2,
        max_k: int = 10,
        random_task_ratio: float = 0.2,
        nb_em_init: int = 1,
        criterion: str = "aic",
        warm_start: bool = False,
        alp_max_size: int | None = None,
        reward_range: Sequence[float] | None = None,
    ) -> None:
        self.low, self.high = _bounds(low, high)
        self.seed = integer("seed", seed, accepted="an integer")
        self.fit_rate = integer("fit_rate", fit_rate, low=2, accepted="an integer >= 2 (episodes)")
        self.min_k = integer("min_k", min_k, low=1, accepted="an integer >= 1 (components)")
        self.max_k = integer(
            "max_k", max_k, low=self.min_k, accepted=f"an integer >= min_k ({self.min_k})"
        )
        self.random_task_ratio = number(
            "random_task_ratio", random_task_ratio, low=0, high=1, accepted="a number in [0, 1]"
        )
        self.nb_em_init = integer("nb_em_init", nb_em_init, low=1, accepted="an integer >= 1")
        if criterion not in CRITERIA:
            raise OptionError(
                "unknown criterion", key="criterion", value=criterion, accepted=", ".join(CRITERIA)
            )
        self.criterion = criterion
        if not isinstance(warm_start, bool):
            raise OptionError(
                "must be true or false",
                key="warm_start",
                value=warm_start,
                accepted="true or false",
            )
        self.warm_start = warm_start
        self.alp_max_size = (
            None
            if alp_max_size is None
            else integer("alp_max_size", alp_max_size, low=2, accepted="an integer >= 2, or none")
        )
        self.reward_range = check_reward_range(reward_range)
        self._span = np.where(self.high > self.low, self.high - self.low, 1.0)
        self._rng = np.random.default_rng(self.seed)
        self._alp = ALPComputer(self.low.size, self.alp_max_size)
        self._points: list[np.ndarray] = []  # [unit task..., ALP], the latest fit_rate
        self._gmms: dict[int, Any] = {}
        self._gmm: Any = None
        self._state = ALPGMMState()

    @property
    def dims(self) -> int:
        return int(self.low.size)

    # ------------------------------------------------------------------------------ sampling
    def sample(self) -> np.ndarray:
        """The next task: a point of the box (float64, shape ``(dims,)``)."""
        bootstrap = self._gmm is None or self._state.episodes < self.fit_rate
        if bootstrap or self._rng.random() < self.random_task_ratio:
            self._state.random_samples += 1
            return self._rng.uniform(self.low, self.high)
        self._state.gmm_samples += 1
        alps = np.clip(self._gmm.means_[:, -1], 0.0, None)
        total = float(alps.sum())
        if total > 0:
            idx = int(self._rng.choice(alps.size, p=alps / total))
        else:
            idx = int(self._rng.integers(alps.size))
        mean = self._gmm.means_[idx, :-1]
        cov = self._gmm.covariances_[idx, :-1, :-1]
        unit = self._rng.multivariate_normal(mean, cov, method="eigh")
        return np.clip(self.low + unit * self._span, self.low, self.high)

    # ------------------------------------------------------------------------------ learning
    def normalise(self, reward: float) -> float:
        """``reward`` on the scale the ALP uses (``reward_range`` onto [0, 1], or as given)."""
        if self.reward_range is None:
            return float(reward)
        return float(np.interp(reward, self.reward_range, (0.0, 1.0)))

    def update(self, task: np.ndarray | Sequence[float], reward: float) -> float:
        """Hear an episode: the task it ran (a point of the box) and its return; the ALP it
        gave. Fits the mixtures every ``fit_rate`` episodes."""
        point = np.asarray(task, dtype=float).reshape(-1)
        if point.shape != self.low.shape:
            raise ValueError(f"task {point.tolist()} has {point.size} values, not {self.dims}")
        unit = (point - self.low) / self._span
        alp = self._alp.compute(unit, self.normalise(reward))
        self._points.append(np.append(unit, alp))
        if len(self._points) > self.fit_rate:
            del self._points[0]
        self._state.episodes += 1
        self._state.last_alp = alp
        if self._state.episodes % self.fit_rate == 0:
            self._fit()
        return alp

    def _fit(self) -> None:
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.mixture import GaussianMixture
        from threadpoolctl import threadpool_limits

        data = np.asarray(self._points)
        # on a grid the points repeat: more components than distinct points cannot be fitted
        distinct = len(np.unique(data, axis=0))
        best, best_score = None, math.inf
        # 250 points in a few dimensions: BLAS threads only add overhead (measured 2-10x)
        with threadpool_limits(limits=1), warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            for k in range(self.min_k, max(self.min_k, min(self.max_k, distinct)) + 1):
                gmm = self._mixture(k, GaussianMixture)
                gmm.fit(data)
                score = self._score(gmm, data)
                if score < best_score:
                    best, best_score = gmm, score
        self._gmm = best
        self._record(data)

    def _mixture(self, k: int, factory: Any) -> Any:
        gmm = self._gmms.get(k)
        if gmm is None:
            gmm = factory(
                n_components=k,
                covariance_type="full",
                random_state=self.seed,
                warm_start=self.warm_start,
                n_init=self.nb_em_init,
            )
            self._gmms[k] = gmm
        return gmm

    def _score(self, gmm: Any, data: np.ndarray) -> float:
        if self.criterion == "bic":
            return float(gmm.bic(data))
        aic = float(gmm.aic(data))
        if self.criterion == "aic":
            return aic
        n, d = data.shape
        p = gmm.n_components * (d * (d + 1) / 2 + d + 1) - 1
        return aic + (2 * p * (p + 1) / (n - p - 1) if n - p - 1 > 0 else math.inf)

    def _record(self, data: np.ndarray) -> None:
        gmm = self._gmm
        s = self._state
        s.fits += 1
        s.fitted_at.append(s.episodes)
        s.ks.append(int(gmm.n_components))
        s.mean_alp = float(data[:, -1].mean())
        s.weights = [round(float(w), 6) for w in gmm.weights_]
        means = np.array(gmm.means_, dtype=float)
        means[:, :-1] = self.low + means[:, :-1] * self._span
        s.means = [[round(float(v), 6) for v in m] for m in means]
        s.alps = [round(float(m[-1]), 6) for m in gmm.means_]

    def state(self) -> ALPGMMState:
        """A copy of where the teacher got to (episodes, fits, the current mixture)."""
        return ALPGMMState(**self._state.to_json())
