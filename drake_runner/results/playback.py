"""Meshcat playback of a :class:`~drake_runner.results.solution.GaitSolution`: a recorded animation.

The solution covers one stride [0, 2T] (a step and its mirror). :func:`record_playback` repeats it
``strides`` times (stride k shifted forward by k·2·step_length on ``base_x`` and on every world x
coordinate) and records into a Meshcat animation:

- the skeleton's geometry: the model's visuals through a ``MeshcatVisualizer``, posed per frame by
  setting the plant positions and force-publishing the diagram at the frame's recording time;
- the ground (a flat grey box, top face at z = 0);
- footprints: every contact point of the stance foot at its lowest position during each support
  phase, a small flat box (static, drawn for all strides);
- the ground reaction force as an arrow (cylinder + cone) standing on the ZMP, ``grf_scale_m_per_bw``
  metres per body weight, hidden in flight (the ``visible`` property is animated);
- the centre-of-mass path (a static line) and a small sphere riding on it.

Time: recording time t_rec = t_solution / ``time_scale`` (``time_scale`` = 1 real time, 0.25 four
times slower). Frames are at ``frames_per_second`` of recording time; solution arrays are linearly
interpolated to the frame times. The animation loops (``kLoopRepeat``, many repetitions, autoplay).

Scene paths (under ``ROOT`` = ``/drake_runner``): ``ground``, ``footprints/<stride>_<step>/<point>``,
``grf`` (with ``shaft`` and ``head``), ``com_path``, ``com``; the skeleton is where the
``MeshcatVisualizer`` puts it (``/drake/visualizer``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drake_runner.errors import InputError

ROOT = "/drake_runner"
GRF_PATH = f"{ROOT}/grf"
COM_PATH = f"{ROOT}/com"
NUM_TRANSLATIONS = 3                      # base_x, base_y, base_z are metres; all else radians
ARROW_RADIUS_M = 0.012
ARROW_HEAD_M = 0.06
MIN_ARROW_M = ARROW_HEAD_M + 0.005
REPETITIONS = 1_000_000                   # "loop forever" in Meshcat's animation controls


@dataclass
class PlaybackRecording:
    """What :func:`record_playback` recorded (the animation itself lives in ``meshcat``).

    Per-frame arrays (length ``num_frames``): ``t_recording_s`` (recording time of frame j = j / fps),
    ``t_solution_s`` (solution time, across strides), ``grf_visible`` (arrow shown: ZMP defined),
    ``arrow_length_m``, ``q`` (frames × 55, positions published, base_x shifted per stride)."""

    meshcat: Any
    model: Any
    frames_per_second: float
    time_scale: float
    strides: int
    t_recording_s: np.ndarray
    t_solution_s: np.ndarray
    grf_visible: np.ndarray
    arrow_length_m: np.ndarray
    q: np.ndarray
    footprints_m: np.ndarray = field(repr=False)     # (K, 3) footprint centres, world

    @property
    def num_frames(self) -> int:
        return len(self.t_recording_s)

    @property
    def duration_s(self) -> float:
        """Recording length, s (last frame's time)."""
        return float(self.t_recording_s[-1])


def model_for_playback(solution):
    """The solution's human, built with a scene graph (from the case stored in ``summary.json``)."""
    if not solution.has_case:
        raise InputError("this solution records no case: pass model=build_human(..., with_scene_graph=True)")
    return solution.case().build_model(with_scene_graph=True)


def _interp_rows(t_query: np.ndarray, t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Linear interpolation of the rows of ``values`` (N, m) sampled at ``t`` (N,), at ``t_query``;
    a NaN neighbour makes the result NaN (flight, for the ZMP)."""
    i = np.clip(np.searchsorted(t, t_query, side="right") - 1, 0, len(t) - 2)
    w = ((t_query - t[i]) / (t[i + 1] - t[i]))[:, None]
    w = np.clip(w, 0.0, 1.0)
    return values[i] * (1.0 - w) + values[i + 1] * w


def stride_frames(solution, strides: int, time_scale: float, frames_per_second: float):
    """Frame times and the interpolated, stride-shifted arrays. Returns a dict of per-frame arrays
    ``t_rec``, ``t_sim``, ``q`` (F, 55), ``grf`` (F, 3), ``zmp`` (F, 2), ``com`` (F, 3)."""
    t = np.asarray(solution.t_s, dtype=float)
    stride_time = float(t[-1])
    shift_W = solution.stride_shift_m()
    total_sim = strides * stride_time
    num_frames = int(math.floor(total_sim / time_scale * frames_per_second + 1e-9)) + 1
    t_rec = np.arange(num_frames) / frames_per_second
    t_sim = np.minimum(t_rec * time_scale, total_sim)
    k = np.minimum(np.floor(t_sim / stride_time + 1e-12), strides - 1)
    local = np.clip(t_sim - k * stride_time, 0.0, stride_time)
    d = k[:, None] * shift_W[None, :]
    q = _interp_rows(local, t, solution.q)
    for axis, name in ((0, "base_x"), (2, "base_z")):
        q[:, solution.position_names.index(name)] += d[:, axis]
    grf = _interp_rows(local, t, solution.grf_N)
    zmp = _interp_rows(local, t, solution.zmp_m) + d[:, :2]
    com = _interp_rows(local, t, solution.com_m) + d
    return {"t_rec": t_rec, "t_sim": t_sim, "q": q, "grf": grf, "zmp": zmp, "com": com}


def footprints(solution, model, plant_context, strides: int) -> list[tuple[str, np.ndarray]]:
    """Footprint marks: for each support phase (right foot in the first step, left in the second)
    each contact point of that foot at its lowest sample during support. Returns
    [(path suffix, p_W (3,))] for all strides."""
    plant = model.plant
    t = np.asarray(solution.t_s)
    T = float(solution.summary.step_time_s)
    support = np.isfinite(solution.zmp_m[:, 0])
    shift_W = solution.stride_shift_m()
    marks = []
    for step, side in ((0, "r_"), (1, "l_")):
        in_step = (t <= T + 1e-12) if step == 0 else (t > T + 1e-12)
        samples = np.flatnonzero(support & in_step)
        names = [n for n in model.contact_points if n.startswith(side)]
        if not len(samples) or not names:
            continue
        p = np.empty((len(samples), len(names), 3))
        for a, s in enumerate(samples):
            plant.SetPositions(plant_context, solution.q[s])
            for b, name in enumerate(names):
                p[a, b] = model.p_WC(plant_context, name)
        lowest = np.argmin(p @ solution.ground().normal_W, axis=0)
        for b, name in enumerate(names):
            p_W = p[lowest[b], b].copy()
            for k in range(strides):
                marks.append((f"{k}_{step}/{name}", p_W + k * shift_W))
    return marks


MAX_STRIDES = 50                          # a replay's length (frames ∝ strides / time scale) stays bounded
TIME_SCALE_RANGE = (0.01, 100.0)


def check_replay_options(strides, time_scale, strides_name: str = "strides =",
                         time_scale_name: str = "time scale =") -> None:
    """Refuse a replay's ``strides`` outside 1 … ``MAX_STRIDES`` or ``time_scale`` outside
    ``TIME_SCALE_RANGE`` (named in the message as ``strides_name`` / ``time_scale_name``)."""
    if isinstance(strides, bool) or int(strides) != strides or not 1 <= strides <= MAX_STRIDES:
        raise InputError(f"{strides_name} {strides!r}: allowed integer 1 ≤ strides ≤ {MAX_STRIDES}")
    lo, hi = TIME_SCALE_RANGE
    if not lo <= time_scale <= hi:
        raise InputError(f"{time_scale_name} {time_scale!r}: allowed {lo:g} ≤ time scale ≤ {hi:g} "
                         "(1 real time, 0.25 four times slower)")


def record_playback(solution, meshcat=None, *, model=None, strides: int = 3, time_scale: float = 1.0,
                    frames_per_second: float = 60.0, grf_scale_m_per_bw: float = 1.0,
                    camera: bool = True) -> PlaybackRecording:
    """Record the solution's stride, repeated ``strides`` times, into ``meshcat`` (default: a new
    ``Meshcat()``) and publish the recording (looping, autoplay). ``model``: a human built with
    ``with_scene_graph=True`` whose diagram is not built yet (default: from the stored case).
    ``time_scale``: playback speed (1 = real time, 0.25 = slow motion ×4). Returns a
    :class:`PlaybackRecording`."""
    from pydrake.geometry import Box, Cylinder, Meshcat, MeshcatAnimation, MeshcatCone, Rgba, Sphere
    from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

    check_replay_options(strides, time_scale)
    if not (frames_per_second > 0 and math.isfinite(frames_per_second)):
        raise InputError(f"frames per second = {frames_per_second!r}: must be > 0")
    strides = int(strides)
    if meshcat is None:
        meshcat = Meshcat()
    if model is None:
        model = model_for_playback(solution)
    if list(model.position_names) != list(solution.position_names):
        raise InputError("the model's coordinates differ from the solution's position_names")
    diagram = model.build_diagram(meshcat)
    context = diagram.CreateDefaultContext()
    plant = model.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)

    frames = stride_frames(solution, strides, time_scale, frames_per_second)
    body_weight = solution.summary.body_weight_N
    ground = solution.ground()
    R_tilt = RotationMatrix(ground.tilt_from_level())

    # static scene: ground (a plate on the ground plane), footprints, COM path
    meshcat.Delete(ROOT)
    x_end = strides * float(solution.stride_shift_m()[0]) + float(np.nanmax(solution.q[:, 0]))
    x_start = float(np.nanmin(solution.q[:, 0])) - 1.0
    ground_length = (x_end + 1.0 - x_start) / ground.normal_W[2]
    x_mid = x_start + (x_end + 1.0 - x_start) / 2
    meshcat.SetObject(f"{ROOT}/ground", Box(ground_length, 3.0, 0.01), Rgba(0.75, 0.75, 0.72, 1.0))
    meshcat.SetTransform(f"{ROOT}/ground", RigidTransform(
        R_tilt, np.array([x_mid, 0.0, float(ground.height_m(x_mid, 0.0))]) - 0.005 * ground.normal_W))
    marks = footprints(solution, model, plant_context, strides)
    for suffix, p_W in marks:
        path = f"{ROOT}/footprints/{suffix}"
        color = Rgba(0.8, 0.2, 0.2, 1.0) if "/r_" in path else Rgba(0.2, 0.3, 0.8, 1.0)
        meshcat.SetObject(path, Box(0.025, 0.018, 0.002), color)
        meshcat.SetTransform(path, RigidTransform(R_tilt, [p_W[0], p_W[1], float(ground.height_m(*p_W[:2])) + 0.0011]))
    meshcat.SetLine(f"{ROOT}/com_path", np.ascontiguousarray(frames["com"].T), 2.0, Rgba(0.9, 0.5, 0.0, 1.0))
    meshcat.SetObject(COM_PATH, Sphere(0.025), Rgba(0.9, 0.5, 0.0, 1.0))
    meshcat.SetObject(f"{GRF_PATH}/shaft", Cylinder(ARROW_RADIUS_M, 1.0), Rgba(0.1, 0.7, 0.1, 1.0))
    meshcat.SetObject(f"{GRF_PATH}/head", MeshcatCone(ARROW_HEAD_M, 2.5 * ARROW_RADIUS_M, 2.5 * ARROW_RADIUS_M),
                      Rgba(0.1, 0.7, 0.1, 1.0))
    meshcat.SetProperty("/Grid", "visible", False)       # our ground replaces Meshcat's grid
    meshcat.SetProperty("/Axes", "visible", False)
    if camera:
        mid = 0.5 * (x_start + 1.0 + x_end)
        distance = max(3.0, 0.6 * (x_end - x_start))
        meshcat.SetCameraPose([mid, -distance, 1.2], [mid, 0.0, 0.9])

    # the animation
    meshcat.DeleteRecording()
    meshcat.StartRecording(frames_per_second=frames_per_second, set_visualizations_while_recording=True)
    num = len(frames["t_rec"])
    visible = np.zeros(num, dtype=bool)
    lengths = np.zeros(num)
    flip = RotationMatrix(RollPitchYaw(math.pi, 0.0, 0.0))
    for j in range(num):
        t_rec = (j + 0.25) / frames_per_second      # inside frame j (Meshcat floors t·fps)
        context.SetTime(t_rec)
        plant.SetPositions(plant_context, frames["q"][j])
        diagram.ForcedPublish(context)
        meshcat.SetTransform(COM_PATH, RigidTransform(frames["com"][j]), t_rec)
        f = frames["grf"][j]
        zmp = frames["zmp"][j]
        show = bool(np.all(np.isfinite(zmp)) and f[2] > 0)
        visible[j] = show
        meshcat.SetProperty(GRF_PATH, "visible", show, t_rec)
        if show:
            length = max(MIN_ARROW_M, grf_scale_m_per_bw * float(np.linalg.norm(f)) / body_weight)
            R = RotationMatrix.MakeFromOneVector(f, 2)
            meshcat.SetTransform(GRF_PATH, RigidTransform(R, [zmp[0], zmp[1], float(ground.height_m(*zmp))]), t_rec)
            shaft = length - ARROW_HEAD_M
            meshcat.SetTransform(f"{GRF_PATH}/shaft", RigidTransform([0.0, 0.0, shaft / 2]), t_rec)
            meshcat.SetProperty(f"{GRF_PATH}/shaft", "scale", [1.0, 1.0, shaft], t_rec)
            meshcat.SetTransform(f"{GRF_PATH}/head", RigidTransform(flip, [0.0, 0.0, length]), t_rec)
            lengths[j] = length
    meshcat.StopRecording()
    animation = meshcat.get_mutable_recording()
    animation.set_loop_mode(MeshcatAnimation.LoopMode.kLoopRepeat)
    animation.set_repetitions(REPETITIONS)
    animation.set_autoplay(True)
    meshcat.PublishRecording()
    return PlaybackRecording(meshcat=meshcat, model=model, frames_per_second=float(frames_per_second),
                             time_scale=float(time_scale), strides=strides, t_recording_s=frames["t_rec"],
                             t_solution_s=frames["t_sim"], grf_visible=visible, arrow_length_m=lengths,
                             q=frames["q"], footprints_m=np.array([p for _, p in marks]).reshape(-1, 3))
