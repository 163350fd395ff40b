"""The ``teachers`` plugin: the published teachers for reaching a target task, as acg
curricula (study methods beside Algorithm 1; docs/teachers.md): ALP-GMM (Portelas et al.,
CoRL 2019), and later CURROT, SPDL and GRADIENT.
"""

from __future__ import annotations

from acg_core.plugin import Registry, impl

__all__: list[str] = []


@impl
def acg_register_curricula(register: Registry) -> None:
    """The teachers (none registered yet)."""
