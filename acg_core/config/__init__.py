"""Configuration: a TOML file read into a validated `Config` (`loader`), its learner's options
resolved by the learner's plugin (`resolve`), and the live components built from it by the
plugin manager (`components`).
"""

from __future__ import annotations

from acg_core.config.components import (
    Components,
    build_components,
    create_component,
    probe_environments,
)
from acg_core.config.loader import (
    ComponentConfig,
    Config,
    CurriculumConfig,
    SpaceConfig,
    parse_config,
    parse_recorded,
    read_config,
)
from acg_core.config.resolve import load_config, resolve_options

__all__ = [
    "ComponentConfig",
    "Components",
    "Config",
    "CurriculumConfig",
    "SpaceConfig",
    "build_components",
    "create_component",
    "load_config",
    "parse_config",
    "parse_recorded",
    "probe_environments",
    "read_config",
    "resolve_options",
]
