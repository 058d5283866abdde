"""``drake-runner play DIR [--strides N] [--time-scale S] [--seconds N]``: watch a result in Meshcat.

Records the stride (repeated ``--strides`` times) as a looping Meshcat animation
(:func:`drake_runner.results.playback.record_playback`), prints the URL and keeps the server alive until
Ctrl-C (or ``--seconds``). The animation autoplays and repeats; its slider is under "Open Controls →
Animations" in the browser.
"""

from __future__ import annotations

import math
import time


PORT_RANGE = (1024, 65535)     # unprivileged TCP ports


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("play", help="play a results directory in Meshcat (browser), looping")
    p.add_argument("dir", metavar="DIR", help="results directory (from drake-runner solve)")
    p.add_argument("--strides", type=int, default=3, metavar="N", help="strides to run (default 3)")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="S",
                   help="playback speed: 1 real time, 0.25 four times slower (default 1)")
    p.add_argument("--seconds", type=float, default=None, metavar="N",
                   help="keep serving N seconds, then exit (default: until Ctrl-C)")
    p.add_argument("--port", type=int, default=None, metavar="P",
                   help="Meshcat port, 1024..65535 or 0 for any free one (default: first free from 7000)")
    p.set_defaults(run=run)


def run(args) -> int:
    from pydrake.geometry import Meshcat

    from drake_runner.errors import InputError
    from drake_runner.results.playback import check_replay_options, record_playback
    from drake_runner.results.solution import GaitSolution

    check_replay_options(args.strides, args.time_scale, "--strides", "--time-scale")
    if args.port is not None and args.port != 0 and not PORT_RANGE[0] <= args.port <= PORT_RANGE[1]:
        raise InputError(f"--port {args.port}: allowed {PORT_RANGE[0]} ≤ port ≤ {PORT_RANGE[1]}, or 0 for any free "
                         "port (default: the first free port from 7000)")
    if args.seconds is not None and not (args.seconds >= 0 and math.isfinite(args.seconds)):
        raise InputError(f"--seconds {args.seconds}: must be a finite number ≥ 0")
    solution = GaitSolution.load(args.dir)
    try:
        meshcat = Meshcat(args.port) if args.port is not None else Meshcat()
    except RuntimeError as error:
        raise InputError(f"--port {args.port}: Meshcat cannot listen there ({_first_line(error)}); "
                         "choose another port or leave --port out") from None
    recording = record_playback(solution, meshcat, strides=args.strides, time_scale=args.time_scale)
    s = solution.summary
    status = "converged" if s.converged else "NOT CONVERGED"
    print(f"Meshcat: {meshcat.web_url()}", flush=True)
    print(f"{s.name} ({status}): {s.speed_mps:g} m/s, "
          f"{recording.strides} stride(s), {recording.duration_s:.2f} s per loop at time scale "
          f"{recording.time_scale:g}, {recording.num_frames} frames (looping)", flush=True)
    if args.seconds is not None:
        time.sleep(max(args.seconds, 0.0))
    else:
        print("press Ctrl-C to stop", flush=True)
        while True:
            time.sleep(1.0)
    return 0


def _first_line(error: Exception) -> str:
    return str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
