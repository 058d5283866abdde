"""``drake-runner export DIR (--html FILE | --mot FILE | --opensim DIR | --c3d FILE) [--force]``: hand a
result on.

- ``--html FILE``: Meshcat's ``StaticHtml()`` of the playback recording (the stride repeated
  ``--strides`` times, ``--time-scale``): one self-contained file that autoplays and loops offline.
- ``--mot FILE``: the stride's coordinates as an OpenSim motion file (:func:`write_mot`): header
  ``<name>``, ``version=1``, ``nRows=``, ``nColumns=``, ``inDegrees=yes``, ``endheader``, then a
  tab-separated table ``time`` + one column per coordinate (``position_names``: ``base_x`` …);
  rotations in degrees, the three base translations in metres (``drake_runner.results.exports``).
- ``--opensim DIR``: an OpenSim model of the same body, the coordinates, the external loads and an
  inverse-dynamics setup (``drake_runner.interop.opensim``).
- ``--c3d FILE``: Plug-in Gait virtual markers and one force platform per footprint
  (``drake_runner.interop.c3d``; needs ezc3d, ``pip install drake_runner[interop]``).

An existing FILE is refused unless ``--force``; files are written to a temporary file beside the
target and renamed into place (an interrupted export leaves no half-written file).
"""

from __future__ import annotations

from pathlib import Path

from drake_runner.errors import InputError
from drake_runner.results.exports import check_file_target, write_html, write_mot
from drake_runner.results.playback import check_replay_options


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("export", help="export a results directory as a self-contained HTML replay, "
                                             "an OpenSim .mot or model directory, and/or a C3D file")
    p.add_argument("dir", metavar="DIR", help="results directory (from drake-runner solve)")
    p.add_argument("--html", metavar="FILE", default=None, help="write Meshcat's static HTML replay here")
    p.add_argument("--mot", metavar="FILE", default=None, help="write an OpenSim .mot motion file here")
    p.add_argument("--opensim", metavar="DIR", default=None,
                   help="write an OpenSim model, motion, external loads and inverse-dynamics setup into DIR")
    p.add_argument("--c3d", metavar="FILE", default=None,
                   help="write Plug-in Gait markers and force-platform channels as a C3D file (needs ezc3d)")
    p.add_argument("--force", action="store_true", help="replace existing FILE(s)")
    p.add_argument("--strides", type=int, default=3, metavar="N", help="strides in the HTML replay (default 3)")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="S",
                   help="HTML replay speed: 1 real time, 0.25 four times slower (default 1)")
    p.set_defaults(run=run)


def run(args) -> int:
    from drake_runner.interop.c3d import require_ezc3d
    from drake_runner.interop.opensim import check_directory_target
    from drake_runner.results.solution import GaitSolution

    if args.html is None and args.mot is None and args.opensim is None and args.c3d is None:
        raise InputError("export: give --html FILE and/or --mot FILE, --opensim DIR, --c3d FILE")
    check_replay_options(args.strides, args.time_scale, "--strides", "--time-scale")
    files = [Path(p) for p in (args.html, args.mot, args.c3d) if p is not None]
    targets = files + ([Path(args.opensim)] if args.opensim is not None else [])
    if len({t.absolute() for t in targets}) < len(targets):
        raise InputError("export: two of --html, --mot, --c3d and --opensim name the same path")
    for target in files:                    # check all before writing any
        check_file_target(target, args.force)
    if args.opensim is not None:
        check_directory_target(Path(args.opensim), args.force)
    if args.c3d is not None:
        require_ezc3d()
    solution = GaitSolution.load(args.dir)
    if args.mot is not None:
        write_mot(solution, args.mot, force=args.force)
        print(f"wrote {args.mot} ({len(solution.t_s)} rows, {len(solution.position_names)} coordinates, degrees)")
    if args.opensim is not None:
        from drake_runner.interop.opensim import write_opensim

        write_opensim(solution, args.opensim, force=args.force)
        print(f"wrote {args.opensim} (model.osim, coordinates.mot, external_loads.mot/.xml, inverse_dynamics.xml)")
    if args.c3d is not None:
        from drake_runner.interop.c3d import write_c3d

        write_c3d(solution, args.c3d, force=args.force)
        print(f"wrote {args.c3d} (Plug-in Gait markers, one force platform per footprint)")
    if args.html is not None:
        write_html(solution, args.html, force=args.force, strides=args.strides, time_scale=args.time_scale)
        print(f"wrote {args.html} (self-contained Meshcat replay, {args.strides} stride(s))")
    return 0
