"""drake_runner: predictive dynamics of 3D human running and walking on Drake."""

__version__ = "0.1.0"
