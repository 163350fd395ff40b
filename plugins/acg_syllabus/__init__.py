"""The ``syllabus`` plugin (distribution extra ``acg[syllabus]``): Syllabus's domain
randomisation, sequential curriculum, prioritised level replay and learning progress as acg
curricula, i.e. as methods of a study beside Algorithm 1 (``docs/curricula.md``).

The adapters are registered whether or not ``syllabus-rl`` is installed, so ``acg plugins
list`` shows them; building one without it is refused with one line naming the extra (exit 2).
The workarounds for Syllabus 0.7 are in :mod:`acg_syllabus._compat`.
"""

from __future__ import annotations

from acg_core.plugin import Registry, impl

from .adapters import (
    SyllabusDomainRandomization,
    SyllabusLearningProgress,
    SyllabusPLR,
    SyllabusSequential,
)

__all__ = [
    "SyllabusDomainRandomization",
    "SyllabusLearningProgress",
    "SyllabusPLR",
    "SyllabusSequential",
]


@impl
def acg_register_curricula(register: Registry) -> None:
    for cls, description in (
        (SyllabusDomainRandomization, "Syllabus DomainRandomization: uniform over the grid"),
        (SyllabusSequential, "Syllabus SequentialCurriculum, a stage gated by the threshold"),
        (SyllabusPLR, "Syllabus PrioritizedLevelReplay, scored with the learner's values"),
        (SyllabusLearningProgress, "Syllabus LearningProgress, rates from training episodes"),
    ):
        register.add(cls.name, cls, description=description)
