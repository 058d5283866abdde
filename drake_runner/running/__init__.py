"""Running prediction: the symmetric step formulation of thesis ch. 7-8."""
