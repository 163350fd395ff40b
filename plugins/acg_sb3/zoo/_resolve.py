"""``hyperparams = "zoo"`` resolved for a config: the learner's options merged and validated,
the zoo's wrappers put in the gymnasium parametriser's options, and the lines ``acg config
check --show`` prints. The one call the config loader needs (see docs/_zoo_section.md)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from acg_core.errors import OptionError

from ..options import validate_options
from ._merge import ResolvedOption, merge, show_lines, zoo_defaults
from ._settings import ZooSettings, zoo_settings

__all__ = ["ZooResolution", "resolve_hyperparams"]

_KEY = "hyperparams"
_VALUES = ("zoo",)


@dataclass(frozen=True)
class ZooResolution:
    """A config's ``[learner]`` and ``[parametriser]`` options with the zoo's settings in.

    :param learner_options: the merged options, checked, without ``hyperparams``: what the
        learner is built with and what the run records (so its fingerprint names the values,
        not the zoo's version).
    :param parametriser_options: the parametriser's options, with the zoo's ``wrappers``
        where the config gives none.
    """

    learner_options: dict[str, Any]
    parametriser_options: dict[str, Any]
    settings: ZooSettings
    resolved: tuple[ResolvedOption, ...]
    own_wrappers: bool

    def lines(self) -> list[str]:
        """What ``acg config check --show`` prints."""
        return show_lines(list(self.resolved), self.settings, own_wrappers=self.own_wrappers)


def resolve_hyperparams(
    algorithm: str,
    learner_options: Mapping[str, Any],
    parametriser: str,
    parametriser_options: Mapping[str, Any],
    *,
    directory: Path | None = None,
) -> ZooResolution | None:
    """``None`` when ``learner_options`` has no ``hyperparams``; else the zoo's settings for
    ``algorithm`` on the gymnasium parametriser's ``env_id``, under the user's own keys.

    :param directory: zoo-format files instead of the installed zoo's (tests).
    :raises OptionError: ``hyperparams`` is not ``"zoo"``, the parametriser is not
        ``gymnasium``, the zoo has no entry (see :func:`zoo_settings`), or the merged options
        are refused (a value that came from the zoo says so).
    """
    value = learner_options.get(_KEY)
    if value is None:
        return None
    if value not in _VALUES:
        raise OptionError(
            "unknown source of hyperparameters",
            key=_KEY,
            value=value,
            accepted="\"zoo\" (RL Zoo's tuned settings for the env; pip install 'acg[zoo]')",
        )
    env_id = parametriser_options.get("env_id")
    if parametriser != "gymnasium" or not isinstance(env_id, str):
        raise OptionError(
            f"takes the env id from the gymnasium parametriser, but the parametriser is "
            f"{parametriser!r}",
            key=_KEY,
            value=value,
            accepted='[parametriser] name = "gymnasium" with an env_id, or leave it out',
        )
    zoo = zoo_settings(algorithm, env_id, directory=directory)
    user = {k: v for k, v in learner_options.items() if k != _KEY}
    merged, resolved = merge(user, zoo, zoo_defaults(algorithm))
    try:
        validate_options(algorithm, merged)
    except OptionError as exc:
        top = (exc.key or "").split(".")[0]
        if top not in user and top in zoo.options:
            raise OptionError(
                f"{exc.detail} (the value is {zoo.source}'s: set {top} in [learner] to "
                "override it)",
                key=exc.key,
                value=exc.value,
                accepted=exc.accepted,
            ) from None
        raise
    params = dict(parametriser_options)
    own = "wrappers" in params
    if zoo.wrappers and not own:
        params["wrappers"] = list(zoo.wrappers)
    return ZooResolution(merged, params, zoo, tuple(resolved), own and bool(zoo.wrappers))
