"""Motion parameterisation: B-spline joint trajectories and the time grid they are checked on."""
