"""The parametric double inverted pendulum (placeholder until the pendulum plugin lands)."""
