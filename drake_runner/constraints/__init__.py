"""Constraint families of the predictive-dynamics problem, one small unit each (TOWR style).

Every path constraint is a ``GridConstraint``: at each of its grid samples it states rows of values,
their bounds, the derivative of the values with respect to the per-sample dynamics vector y (the
chain rule to the control points is shared), and a label per row for violation reports.
"""
