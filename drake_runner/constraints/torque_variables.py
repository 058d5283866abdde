"""Joint torques as decision variables: the transcription IPOPT solves (same problem, same optimum).

At every grid sample k the limited torques get variables u_k, in the torque-limit rows' units
(100 N·m), tied to the motion by the equality rows τ_k(x)/100 − u_k = 0. The torque limits
(thesis Eq 7.19) become bounds on u_k and the torque effort Σ_k w_k Σ_j (c_j τ_kj)² (Eq 7.17a,
walking paper Eq 26) a quadratic cost in u, with no dynamics in it.

Why: Drake's IPOPT evaluates costs with their gradient at every point it tries, constraints with
values only (derivatives where it asks for the Jacobian). With the effort a function of x, every
line-search trial point costs an AutoDiff pass through the dynamics; with torque variables only the
accepted iterates do. The KKT system keeps its size: IPOPT gave each torque-limit inequality a slack
variable, which u_k replaces. Measured (cold starts, 2 cores): running 3.0 m/s 333 → 120 IPOPT
iterations, 211 → 70 s; walking 1.2 m/s 1 472 → 81 iterations, 628 → 29 s. SNOPT does worse with
the larger variable set (a warm start stopped with "ill-conditioned null-space basis"), so SNOPT
keeps the plain form.
"""

from __future__ import annotations

import numpy as np

from drake_runner.constraints.base import _drake_function, jacobian_pattern
from drake_runner.constraints.limits import TorqueLimits
from drake_runner.costs.effort import TorqueEffort
from drake_runner.dynamics.grid_evaluator import GridEvaluator


def add_torque_variables(prog, evaluator: GridEvaluator, x_vars, limits: TorqueLimits,
                         efforts: list[TorqueEffort], objective_scale: float, x0: np.ndarray | None,
                         patterns: dict) -> None:
    """Add u_k, their equality rows, bounds and the efforts' quadratic cost (× ``objective_scale``)
    at each of the limits' samples; start u_k at τ_k(x0)/100. Every effort coordinate must be
    limited (its torque has a variable)."""
    tau = evaluator.dynamics.layout.slices["tau"]
    c2 = sum(e.weight * e.c2 for e in efforts) if efforts else np.zeros(tau.stop - tau.start)
    weights_s = evaluator.grid.weights_s
    if efforts and not set(np.flatnonzero(weights_s)) <= set(map(int, limits.samples)):
        raise ValueError("the torque effort spans grid samples without torque-limit rows")
    unit = 1.0 / limits.scale                                   # N·m per unit of u
    effort_channels = set((tau.start + np.flatnonzero(c2)).tolist())
    for k in map(int, limits.samples):
        channels = limits.channels[k]
        if not effort_channels <= set(channels.tolist()):
            raise ValueError(f"sample {k}: a torque in the effort has no limit row, hence no variable")
        n, columns = len(channels), evaluator.sample_variables(k)
        nx = len(columns)
        u = prog.NewContinuousVariables(n, f"tau_{k}")
        lower, upper = limits.bounds(k)
        prog.AddBoundingBoxConstraint(lower, upper, u)

        def torques(x_k, jac, k=k, channels=channels):
            y, dy = evaluator.sample(k, x_k, jac)
            return y[channels] / unit, (dy[channels] / unit if jac else None)

        def rows(z, jac, torques=torques, n=n, nx=nx):
            value, J = torques(z[:nx], jac)
            return value - z[nx:], (np.hstack([J, -np.eye(n)]) if jac else None)

        binding = prog.AddConstraint(_drake_function(rows), np.zeros(n), np.zeros(n), np.r_[x_vars[columns], u],
                                     description=f"t={evaluator.grid.times_s[k]:.4f}s: joint torques")
        key = ("torque variables", k)
        if key not in patterns:
            pattern = jacobian_pattern(torques, evaluator.num_active, nx, seed=k)
            patterns[key] = list(zip(*map(np.ndarray.tolist, np.nonzero(pattern)))) + [(i, nx + i) for i in range(n)]
        binding.evaluator().SetGradientSparsityPattern(patterns[key])
        q_diag = 2.0 * objective_scale * weights_s[k] * c2[channels - tau.start] * unit ** 2
        if np.any(q_diag):
            prog.AddQuadraticCost(np.diag(q_diag), np.zeros(n), u, is_convex=True).evaluator().set_description(
                "torque_squared")
        if x0 is not None:
            prog.SetInitialGuess(u, torques(np.asarray(x0, float)[columns], False)[0])
