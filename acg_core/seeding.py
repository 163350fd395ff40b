"""Seeds derived from the run seed.

Each attempt's seed comes from (run seed, iteration, task label) through SHA-256, so results
depend neither on the order nor on the parallelism in which attempts run (docs/algorithm.md,
"Seeds and reproducibility"), and not on the method: the baselines and Algorithm 1 share
their common attempts.
"""

from __future__ import annotations

import hashlib

__all__ = ["derive_seed"]


def derive_seed(run_seed: int, *parts: object) -> int:
    """A 31-bit seed determined by ``run_seed`` and ``parts`` (any values with a stable
    ``str``)."""
    text = "\x1f".join([str(int(run_seed)), *(str(p) for p in parts)])
    digest = hashlib.sha256(text.encode("utf-8")).digest()
    return int.from_bytes(digest[:4], "big") & 0x7FFFFFFF
