"""CURROT's parts (plugins/acg_teachers/currot.py): a sliced-Wasserstein step towards target
samples, the optimal assignment, the Nadaraya-Watson regression of returns and the success
buffer, after psclklnk/currot's ``wasserstein_interpolation.py`` and ``currot.py``."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["PROJECTIONS", "KernelRegression", "SuccessBuffer", "assign", "sliced_wasserstein_step"]

#: projections of the sliced Wasserstein distance
PROJECTIONS = 100


def sliced_wasserstein_step(
    source: np.ndarray, target: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Per source point, its move towards ``target`` along the gradient of the sliced
    (squared) Wasserstein distance: on random directions both are sorted and matched by rank;
    the moves are the projected differences, averaged over the directions."""
    dirs = rng.normal(size=(PROJECTIONS, source.shape[1]))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    src, tgt = dirs @ source.T, dirs @ target.T  # (projections, n)
    rank = np.argsort(np.argsort(src, axis=1), axis=1)
    matched = np.take_along_axis(np.sort(tgt, axis=1), rank, axis=1)
    return (matched - src).T @ dirs / PROJECTIONS


def assign(rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The assignment of rows to columns with the least total squared distance."""
    cost = np.sum(np.square(rows[:, None, :] - cols[None, :, :]), axis=-1)
    r, c = linear_sum_assignment(cost)
    return np.asarray(r), np.asarray(c)


class KernelRegression:
    """Nadaraya-Watson regression of returns on tasks with a Gaussian kernel of width
    ``bandwidth``: a prediction averages the training points within ``3 * bandwidth`` (at
    most the nearest half of them), or the 10 nearest where none is that close."""

    def __init__(self, tasks: np.ndarray, returns: np.ndarray, bandwidth: float) -> None:
        self.tasks, self.returns, self.bandwidth = tasks, returns, bandwidth
        self.n_max = max(1, tasks.shape[0] // 2)

    @staticmethod
    def _kth(d2: np.ndarray, k: int) -> np.ndarray:
        """Per row, the ``k``-th smallest value (ties keep more than ``k``)."""
        k = min(k, d2.shape[1])
        return np.partition(d2, k - 1, axis=1)[:, k - 1 : k]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        q = x.reshape(-1, x.shape[-1])
        t = self.tasks
        d2 = np.sum(q * q, axis=1)[:, None] + np.sum(t * t, axis=1)[None, :] - 2.0 * q @ t.T
        d2 = np.maximum(d2, 0.0)
        keep = (d2 <= (3 * self.bandwidth) ** 2) & (d2 <= self._kth(d2, self.n_max))
        none = ~np.any(keep, axis=1)
        keep[none] = d2[none] <= self._kth(d2[none], 10)
        logw = np.where(keep, -d2 / (2 * self.bandwidth**2), -np.inf)
        w = np.exp(logw - np.max(logw, axis=1, keepdims=True))
        pred = (w @ self.returns) / np.sum(w, axis=1)
        return np.asarray(pred.reshape(x.shape[:-1]))


class SuccessBuffer:
    """The tasks the teacher moves failing particles to: until its median return exceeds
    ``delta`` it keeps the best returns seen (each batch's tasks at least as good as its
    median); then only successes (return >= ``delta``), and once full of them the ones that an
    optimal assignment matches to target samples."""

    def __init__(self, delta: float, size: int, epsilon: float, dim: int) -> None:
        self.delta, self.size = delta, size
        self.min_std = 0.005 * epsilon
        self.tasks = np.zeros((1, dim))
        self.returns = np.array([-np.inf])
        self.delta_reached = False
        self.min_ret: float | None = None

    def update(self, tasks: np.ndarray, returns: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """Adds the batch; the mask of the batch's tasks that it did not keep (failures)."""
        if self.min_ret is None:
            self.min_ret = float(np.min(returns))
        if not self.delta_reached:
            return self._improve(tasks, returns)
        return self._successes(tasks, returns, targets)

    def _improve(self, tasks: np.ndarray, returns: np.ndarray) -> np.ndarray:
        med = self.returns.shape[0] // 2
        mask = returns >= self.returns[med]
        n_new = int(np.sum(mask))
        offset = min(med + 1, n_new)  # never shrinks: drops at most as many as it adds
        new_ret = np.concatenate((returns[mask], self.returns[offset:]))
        new_tasks = np.concatenate((tasks[mask], self.tasks[offset:]))
        order = np.argsort(new_ret, kind="stable")[-self.size :]
        kept_new = np.zeros(returns.shape[0], dtype=bool)
        kept_new[np.flatnonzero(mask)[order[order < n_new]]] = True
        self.delta_reached = bool(self.returns[med] > self.delta)
        self.tasks, self.returns = new_tasks[order], new_ret[order]
        return ~kept_new

    def _successes(self, tasks: np.ndarray, returns: np.ndarray, targets: np.ndarray) -> np.ndarray:
        mask = returns >= self.delta
        n_new = int(np.sum(mask))
        if n_new == 0:
            return ~mask
        failing = self.returns < self.delta
        if not np.any(failing) and self.returns.shape[0] >= self.size:
            ext_tasks = np.concatenate((self.tasks, tasks[mask]))
            ext_ret = np.concatenate((self.returns, returns[mask]))
            rows, _ = assign(ext_tasks, targets)
            kept = np.zeros(ext_tasks.shape[0], dtype=bool)
            kept[rows] = True
            mask[mask] = kept[self.tasks.shape[0] :]
            self.tasks, self.returns = ext_tasks[rows], ext_ret[rows]
            return ~mask
        if n_new < int(np.sum(failing)):
            failing = np.zeros_like(failing)
            failing[np.argpartition(self.returns, n_new)[:n_new]] = True
        self.returns = np.concatenate((returns[mask], self.returns[~failing]))[: self.size]
        self.tasks = np.concatenate((tasks[mask], self.tasks[~failing]))[: self.size]
        return ~mask

    def proposals(self, rng: np.random.Generator) -> np.ndarray:
        """``size`` tasks near the buffer's, with Gaussian noise that shrinks as their return
        approaches ``delta`` (from a quarter of the width down to ``min_std``); before the
        buffer is full of successes, drawn from its better half in proportion to how much
        their return exceeds the median."""
        assert self.min_ret is not None
        scale = np.clip(self.delta - self.returns, 0.0, np.inf) / max(
            self.delta - self.min_ret, 1e-12
        )
        stds = self.min_std + scale[:, None] * 0.25 * np.ones(self.tasks.shape[1])
        if not self.delta_reached:
            offset = self.returns.shape[0] // 2
            probs = self.returns[offset:] - self.returns[offset - 1] if offset else None
            if probs is None or np.sum(probs) == 0:
                probs = np.ones(self.returns.shape[0] - offset)
            idx = offset + rng.choice(probs.shape[0], self.size, p=probs / np.sum(probs))
        else:
            fill = rng.choice(self.returns.shape[0], self.size - self.returns.shape[0])
            idx = np.concatenate((np.arange(self.returns.shape[0]), fill))
        centres, stds = self.tasks[idx], stds[idx]
        out = centres + rng.normal(0.0, stds)
        for _ in range(10):  # redraw the noise of those outside the box, at most 10 times
            bad = np.any((out < 0.0) | (out > 1.0), axis=1)
            if not np.any(bad):
                break
            out[bad] = centres[bad] + rng.normal(0.0, stds[bad])
        return np.clip(out, 0.0, 1.0)
