"""Errors that reach the user.

Every error the user can fix (a bad config, an unknown plugin, an impossible range) is an
:class:`AcgError`; the CLI prints its one-line message and exits with code 2, without a
traceback. Anything else is a bug and keeps its traceback.

The errors a plugin's misbehaviour becomes live here too, so that every module may name them
without importing the code that raises them: :class:`OutcomeError` and
:class:`NonFiniteObservation` (an attempt's error, raised by :mod:`acg_core.outcomes` and
:mod:`acg_core.finite_env`), :class:`CostError` (:class:`~acg_core.outcomes.CheckedCost`) and
:class:`CurriculumError` (:mod:`acg_core.envs`). Their old homes re-export them.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

__all__ = [
    "AcgError",
    "ConfigError",
    "CostError",
    "CurriculumError",
    "NonFiniteObservation",
    "OptionError",
    "OutcomeError",
    "PluginError",
    "StoreError",
    "check_options",
]


class AcgError(Exception):
    """A problem the user can fix; shown as one line, exit code 2."""

    exit_code = 2


class ConfigError(AcgError):
    """A configuration value is missing, malformed or out of range.

    The message names the file, the key, the value and what is accepted.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        key: str | None = None,
        value: Any = None,
        accepted: str | None = None,
    ) -> None:
        self.file, self.key, self.value, self.accepted = file, key, value, accepted
        self.detail = message
        super().__init__(self._format())

    def _format(self) -> str:
        parts = []
        if self.file:
            parts.append(f"{self.file}:")
        if self.key:
            where = f"{self.key}"
            if self.value is not None:
                where += f" = {self.value!r}"
            parts.append(where + ":")
        parts.append(self.detail)
        if self.accepted:
            parts.append(f"(accepted: {self.accepted})")
        return " ".join(parts)

    def located(self, file: str | None = None, prefix: str | None = None) -> ConfigError:
        """Return a copy that also names ``file`` and prefixes the key with ``prefix``."""
        key = self.key
        if prefix:
            key = f"{prefix}.{key}" if key else prefix
        return ConfigError(
            self.detail, file=file or self.file, key=key, value=self.value, accepted=self.accepted
        )


class OptionError(ConfigError):
    """A plugin option is unknown or invalid; raised by plugin constructors.

    Plugins raise it with the option's own name as ``key``; the config loader adds the file and
    the table (``learner.eval_every``).
    """


class PluginError(AcgError):
    """A plugin is unknown, registered twice, or failed to load."""


class StoreError(AcgError):
    """The run directory cannot be used (different config, unwritable, corrupt)."""


class OutcomeError(ValueError):
    """An outcome that breaks the learner contract; the message names plugin, field, value."""


class NonFiniteObservation(OutcomeError):
    """An environment gave NaN or inf (:class:`~acg_core.finite_env.FiniteEnv`); the message
    names the simulator, the task and the step. An attempt that meets one ends with it as its
    error, like an outcome that breaks the contract."""


class CostError(AcgError):
    """A cost plugin raised or returned something other than a finite number; ends the run as
    ``failed`` (its ``curriculum.json`` written), naming the plugin, the task and the value."""


class CurriculumError(RuntimeError):
    """A curriculum that broke its contract, or cannot run with this learner: the attempt's
    error, naming the method."""


def check_options(given: dict[str, Any], accepted: Iterable[str], *, plugin: str = "") -> None:
    """Raise :class:`OptionError` for the first key of ``given`` not in ``accepted``."""
    accepted = sorted(accepted)
    for key, value in given.items():
        if key not in accepted:
            what = f"unknown option of plugin '{plugin}'" if plugin else "unknown option"
            raise OptionError(what, key=key, value=value, accepted=", ".join(accepted) or "none")
