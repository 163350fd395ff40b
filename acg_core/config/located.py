"""The one-key :class:`~acg_core.errors.ConfigError` of a configuration file (its path kept
once, the key, value, message and what is accepted given at each refusal)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from acg_core.errors import ConfigError

__all__ = ["ErrorAt"]


@dataclass(frozen=True)
class ErrorAt:
    """Makes the :class:`ConfigError` of one key of the file at ``path``."""

    path: str

    def __call__(
        self, key: str, value: Any, message: str, accepted: str | None = None
    ) -> ConfigError:
        return ConfigError(message, file=self.path, key=key, value=value, accepted=accepted)
