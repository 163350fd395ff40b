"""Configuration: a TOML file read into a validated `Config` (`loader`), and the
live components built from it by the plugin manager (`components`).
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
    load_config,
    parse_config,
    parse_recorded,
)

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
]
