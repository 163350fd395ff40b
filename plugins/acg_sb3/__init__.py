"""Stable-Baselines3 learners (placeholder until the learner plugin lands)."""
