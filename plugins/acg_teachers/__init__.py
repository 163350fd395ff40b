"""The ``teachers`` plugin: the published teachers for reaching a target task, as acg
curricula (study methods beside Algorithm 1; docs/teachers.md): ALP-GMM (Portelas et al.,
CoRL 2019), CURROT (Klink et al., ICML 2022), GRADIENT (Huang et al., NeurIPS 2022) and SPDL
(Klink et al., NeurIPS 2020).

``alp-gmm`` needs scikit-learn (the extra ``acg[teachers]``); without it the plugin is still
listed and building the curriculum is refused with one line naming the extra. ``currot``,
``gradient`` and ``spdl`` need only scipy.
"""

from __future__ import annotations

from acg_core.plugin import Registry, impl

from .alp_gmm import ALPGMM, ALPGMMState
from .curriculum import ALPGMMCurriculum
from .currot import CURROT, CURROTCurriculum, CURROTState
from .gradient import GradientCurriculum
from .spdl import SPDLCurriculum
from .toy_space import ToyCubes

__all__ = [
    "ALPGMM",
    "CURROT",
    "ALPGMMCurriculum",
    "ALPGMMState",
    "CURROTCurriculum",
    "CURROTState",
    "ToyCubes",
]


@impl
def acg_register_curricula(register: Registry) -> None:
    """The teachers."""
    register.add(
        "alp-gmm",
        ALPGMMCurriculum,
        description="ALP-GMM: tasks where absolute learning progress is high (a grid: snapped)",
    )
    register.add(
        "currot",
        CURROTCurriculum,
        description="CURROT: particles moved to the target by constrained optimal transport",
    )
    register.add(
        "gradient",
        GradientCurriculum,
        description="GRADIENT: stages on the Wasserstein geodesic to the target, each gated",
    )
    register.add(
        "spdl",
        SPDLCurriculum,
        description="SPDL: a Gaussian moved to the target under KL and performance constraints",
    )
