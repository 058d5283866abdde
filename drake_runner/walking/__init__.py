"""Walking prediction: the one-step formulation of the walking paper (seed 001)."""
