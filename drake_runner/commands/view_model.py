"""``drake-runner view-model``: the human in Meshcat, neutral standing pose, foot contact points marked."""

from __future__ import annotations

import time


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("view-model", help="show the human model in Meshcat (standing pose)")
    p.add_argument("--seconds", type=float, default=None, metavar="N",
                   help="keep the Meshcat server alive N seconds (default: until Ctrl-C)")
    p.add_argument("--task", choices=("running", "walking", "upper_body"), default="running",
                   help="limit set to load (does not change the standing pose)")
    p.set_defaults(run=run)


def run(args) -> int:
    from pydrake.geometry import Meshcat

    from drake_runner.model.human import build_human
    from drake_runner.model.viewer import show_model

    meshcat = Meshcat()
    model = show_model(meshcat, build_human(limit_set=args.task, with_scene_graph=True))
    print(f"Meshcat: {meshcat.web_url()}")
    print(f"human: {model.plant.num_positions()} DOFs, {model.total_mass_kg:.2f} kg, {model.stature_m:.2f} m, "
          f"{len(model.contact_points)} contact points (heel yellow, ball green, toe blue)")
    if args.seconds is not None:
        time.sleep(max(args.seconds, 0.0))
    else:
        print("press Ctrl-C to stop")
        while True:
            time.sleep(1.0)
    return 0
