"""Seeds derived from the run seed, and the range a seed and a number of seeds may take.

Each attempt's seed comes from (run seed, iteration, task label) through SHA-256, so results
depend neither on the order nor on the parallelism in which attempts run (docs/algorithm.md,
"Seeds and reproducibility"), and not on the method: the baselines and Algorithm 1 share
their common attempts.

A run seed is an integer from 0 to :data:`MAX_SEED` (numpy's ``RandomState`` and every
seeding function acg hands one to accept that range); a command that runs several seeds
(``acg study --seeds K``, ``acg train --seeds K``) runs at most :data:`MAX_SEEDS`, and all of
them within that range: :func:`check_seeds` refuses anything else before anything is made.
"""

from __future__ import annotations

import hashlib

from acg_core.errors import ConfigError

__all__ = ["MAX_SEED", "MAX_SEEDS", "check_seeds", "derive_seed"]

#: the largest run seed: numpy's ``RandomState`` accepts 0 .. 2**32 - 1
MAX_SEED = 2**32 - 1
#: the most seeds one command runs (each is a whole run directory)
MAX_SEEDS = 1000


def derive_seed(run_seed: int, *parts: object) -> int:
    """A 31-bit seed determined by ``run_seed`` and ``parts`` (any values with a stable
    ``str``)."""
    text = "\x1f".join([str(int(run_seed)), *(str(p) for p in parts)])
    digest = hashlib.sha256(text.encode("utf-8")).digest()
    return int.from_bytes(digest[:4], "big") & 0x7FFFFFFF


def check_seeds(first: int, count: int, *, first_key: str, count_key: str = "--seeds") -> range:
    """The seeds ``first + 0 .. count-1``, when ``count`` is from 1 to :data:`MAX_SEEDS` and
    every seed is from 0 to :data:`MAX_SEED`.

    :raises ConfigError: naming ``count_key`` or ``first_key``, the value and the range.
    """
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_SEEDS:
        raise ConfigError(
            f"must be from 1 to {MAX_SEEDS}",
            key=count_key,
            value=count,
            accepted=f"an integer from 1 to {MAX_SEEDS} (seeds to run)",
        )
    if isinstance(first, bool) or not isinstance(first, int) or not 0 <= first <= MAX_SEED:
        raise ConfigError(
            f"must be from 0 to {MAX_SEED}",
            key=first_key,
            value=first,
            accepted=f"an integer from 0 to {MAX_SEED} (2**32 - 1)",
        )
    if first + count - 1 > MAX_SEED:
        raise ConfigError(
            f"the last seed {first}+{count - 1} would pass {MAX_SEED}",
            key=count_key,
            value=count,
            accepted=f"seeds that end at {MAX_SEED} or before, from {first_key} = {first}",
        )
    return range(first, first + count)
