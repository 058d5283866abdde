"""Inverse dynamics with the ground reaction recovered at the zero-moment point (two-step algorithm)."""
