"""The held-out test set: checkpoints, the test tasks, their evaluation (``docs/evaluation.md``).

Import from the modules themselves (:mod:`acg_core.evaluation.checkpoints`, ...).
"""
