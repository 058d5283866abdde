"""``drake-runner model``: summary of the 55-DOF human (DOFs, active DOFs for a task, mass, segments)."""

from __future__ import annotations

import json
import math

import numpy as np

TASKS = ("running", "walking", "upper_body", "none")


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("model", help="print the human model summary (DOFs, limits, segments)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--task", choices=TASKS, default="running",
                   help="limit set and freeze set to report (default: running; 'none' = running limits, nothing frozen)")
    p.add_argument("--stature", type=float, default=None, metavar="M", help="scale to this stature (m)")
    p.add_argument("--mass", type=float, default=None, metavar="KG", help="scale to this body mass (kg)")
    p.set_defaults(run=run)


def summary(task: str = "running", stature_m: float | None = None, body_mass_kg: float | None = None) -> dict:
    """The model summary as a JSON-ready dict (angles in rad, torques in N m, lengths in m)."""
    from drake_runner.model.human import build_human

    limit_set = "running" if task == "none" else task
    model = build_human(limit_set=limit_set, stature_m=stature_m, body_mass_kg=body_mass_kg)
    plant = model.plant
    active = set(model.active_indices(task).tolist())
    qnum = {i: q for q, i in model.thesis_index.items()}
    joints = []
    for i, name in enumerate(model.position_names):
        effort = float(max(abs(model.tau_lower[i]), abs(model.tau_upper[i])))
        joints.append({
            "index": i,
            "name": name,
            "thesis": qnum.get(i, ""),
            "lower": float(model.q_lower[i]) if math.isfinite(model.q_lower[i]) else None,
            "upper": float(model.q_upper[i]) if math.isfinite(model.q_upper[i]) else None,
            "effort": effort,
            "active": i in active,
        })
    segments = [
        {"name": s.name, "parent": s.parent, "length_m": s.length_m, "mass_kg": s.mass_kg,
         "table_i": list(s.table_i)}
        for s in model.data.segments.values()
    ]
    return {
        "num_positions": plant.num_positions(),
        "num_velocities": plant.num_velocities(),
        "num_actuators": plant.num_actuators(),
        "task": task,
        "limit_set": limit_set,
        "num_active": len(active),
        "total_mass_kg": model.total_mass_kg,
        "stature_m": model.stature_m,
        "joints": joints,
        "segments": segments,
        "contact_points": {n: {"body": c.body_name, "p_BC": c.p_BC.tolist()} for n, c in model.contact_points.items()},
    }


def run(args) -> int:
    s = summary(args.task, args.stature, args.mass)
    if args.json:
        print(json.dumps(s, indent=1))
        return 0
    print(f"human model: {s['num_positions']} positions, {s['num_velocities']} velocities, "
          f"{s['num_actuators']} actuators; task '{s['task']}': {s['num_active']} active DOFs")
    print(f"total mass {s['total_mass_kg']:.2f} kg, stature {s['stature_m']:.3f} m")
    print(f"\n{'segment':<14}{'parent':<14}{'length m':>9}{'mass kg':>9}  Table I")
    for seg in s["segments"]:
        print(f"{seg['name']:<14}{seg['parent']:<14}{seg['length_m']:>9.4f}{seg['mass_kg']:>9.3f}  "
              f"{'+'.join(seg['table_i'])}")
    print(f"\n{'#':>3} {'Q':<4}{'joint':<24}{'lower deg':>10}{'upper deg':>10}{'effort Nm':>10}  active")
    for j in s["joints"]:
        lo = "-inf" if j["lower"] is None else f"{np.degrees(j['lower']):.3f}"
        hi = "inf" if j["upper"] is None else f"{np.degrees(j['upper']):.3f}"
        print(f"{j['index']:>3} {j['thesis']:<4}{j['name']:<24}{lo:>10}{hi:>10}{j['effort']:>10.1f}  "
              f"{'yes' if j['active'] else 'frozen'}")
    return 0
