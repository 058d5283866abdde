"""Performance measures (goals) of the predictive-dynamics problem, one small unit each."""
