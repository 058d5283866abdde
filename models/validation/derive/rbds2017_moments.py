"""Running joint moments (hip, knee, ankle; internal net moments, N m/kg) at 2.5, 3.5 and 4.5 m/s by our own
inverse dynamics on the Fukuchi, Fukuchi & Duarte 2017 running dataset (PeerJ 5:e3298; figshare
10.6084/m9.figshare.4543435, CC BY 4.0), into ``running.toml`` and ``running_curves.toml``.

Inputs, in DIR (all from github.com/aaronsfox/pfjrf-methods at commit d23529c95bb9b1071d304cd1cfc1100de50f99e7,
which redistributes the dataset's files for 26 runners, RBDS001-RBDS028 less 006 and 007, and holds A. Fox's
OpenSim processing of them; nothing of it is committed here, only numbers derived from it):
  ``RBDSnnnrunT25/35/45.c3d`` (data/RBDSnnn/) - the dataset's treadmill force plate (300 Hz) and markers (150 Hz);
  ``RBDSnnn_Tvv_ik_complex.mot`` (data/RBDSnnn/ik/Tvv/) - Fox's inverse kinematics, a 7-8 s window of about ten
      strides from markers low-passed at 10 Hz (4th-order Butterworth, zero lag), on
  ``RBDSnnn_complex.osim`` (data/RBDSnnn/scaling/) - his per-runner scaled lower-limb model (Uhlrich et al. 2022,
      Rajagopal-type: 13 bodies, head-arms-trunk lumped into the pelvis, model mass = the runner's mass;
      subtalar and MTP welded; hip_flexion, knee_angle, ankle_angle positive in flexion / dorsiflexion);
  ``participantInfo.csv`` (data/) - the dataset's RBDSinfo (body mass);
  optionally ``RBDSnnnrunT35_marker_tracking_torques.sto`` (simulations/RBDSnnn/T35/marker_tracking/) - Fox's
      torque-driven Moco tracking of one stride at 3.5 m/s, used only as a cross-check (printed).
Needs ``opensim`` (4.6, pip), ``c3d`` and ``scipy``, none of them project dependencies.

    python models/validation/derive/rbds2017_moments.py DIR [WORKDIR]

Procedure. The plate wrench (CAL_MATRIX applied, ANALOG:SCALE -1 included by the reader: force and moment on the
body about the plate's sensor origin, in plate axes) is rotated into the laboratory frame, which is the models'
ground frame (x forward, y up, z right), from FORCE_PLATFORM:CORNERS (plate x = corner 1 - corner 2, y = corner 1 -
corner 4, z = x cross y); the sensor origin is the surface centre minus ORIGIN (in plate axes). Force and moment
are low-passed with the same filter as the markers (4th-order Butterworth at 10 Hz, zero lag; Fox's processing and
the dataset paper use 10 Hz; the same cut-off for kinematics and force avoids the impact artefact of mismatched
filtering, Bisseling & Hof 2006, Kristianslund et al. 2012). Contacts are the rbds2017_running.py contacts (50 Hz
vertical force > 20 N for at least 60 ms); a contact belongs to the foot whose heel marker (R/L.Heel.Bottom) is the
lower at mid-contact; the filtered wrench is applied to that foot's calcaneus during the contact and is zero
outside it (as a force at the sensor origin plus the moment about it, so no centre-of-pressure division is
needed). The IK coordinates are low-passed with the same filter (IK turns smooth markers into slightly noisy angles;
a second pass at 10 Hz leaves the content below 6 Hz within 1 %). OpenSim's InverseDynamicsTool (its own filter
off, muscles excluded) then gives the net joint moments. Moments / participantInfo mass; hip extension = -hip_flexion
moment, knee extension = -knee_angle moment, ankle plantar flexion = -ankle_angle moment.

Per stride (foot strike to the same foot's next strike, both legs, inside the IK window less 0.15 s at each end):
peak hip extension and peak hip flexion moments over the stride, peak knee extension and ankle plantar-flexion moments in stance; each
runner's median over strides, then mean and SD over runners. Curves: 101 points over the stride, runner median,
then mean and SD over runners.

Checks (printed; the first two also in the notes): (1) at 5 % of each rearfoot strike (the dataset's foot-strike
index, RFSI/LFSI) the centre of pressure lies under the heel marker - plate geometry, axes and force-marker timing;
(2) the ankle moment against the quasi-static moment of the plate wrench about the ankle axis (joint centre and axis
from the model's pose) at the instant of the ankle's stance peak: foot inertia is small, so the two agree to a few
per cent if the wrench reached the foot as intended; (3) the mean vertical residual force on the pelvis over the
window / body weight (whole strides: about zero when the plate weight and the model mass agree); (4) at 3.5 m/s, our
per-runner peaks against Fox's tracking torques (one stride each, regularised, pelvis reserves).
"""

from __future__ import annotations

import csv
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

import c3d
import numpy as np
import opensim as osim
from scipy.signal import butter, filtfilt

sys.path.insert(0, str(Path(__file__).resolve().parent))
import toml_blocks  # noqa: E402
from rbds2017_running import CITATION as PLATE_CITATION, G_M_S2, SPEEDS, contacts, masses_kg, read_mot  # noqa: E402

CUTOFF_HZ = 10.0
EVENT_CUTOFF_HZ = 50.0
MAX_STRIDE_S = 1.2
EDGE_S = 0.15          # strides this close to the IK window's ends are dropped (filter and spline end effects)
SIDES = ("r", "l")
ROTATIONAL, TRANSLATIONAL = 1, 2   # osim.Coordinate.MotionType
OWNER = "derive/rbds2017_moments.py"
CITATION = (PLATE_CITATION.replace("treadmill force-plate records", "treadmill force plate and markers")
            + "; inverse dynamics by us (OpenSim 4.6 InverseDynamicsTool) on A. Fox's per-runner scaled models and "
              "inverse kinematics, github.com/aaronsfox/pfjrf-methods @ d23529c (data/RBDSnnn/scaling, ik)")
# measure id -> (moment column stem, sign to the id's positive direction, window)
MEASURES = {"peak_hip_extension_moment_Nm_kg": ("hip_flexion", -1.0, "stride"),
            "peak_hip_flexion_moment_Nm_kg": ("hip_flexion", 1.0, "stride"),
            "peak_knee_extension_moment_Nm_kg": ("knee_angle", -1.0, "stance"),
            "peak_ankle_plantarflexion_moment_Nm_kg": ("ankle_angle", -1.0, "stance")}
CURVES = {"hip_extension_moment_Nm_kg": ("hip_flexion", -1.0), "knee_extension_moment_Nm_kg": ("knee_angle", -1.0),
          "ankle_plantarflexion_moment_Nm_kg": ("ankle_angle", -1.0)}


class PlateRecord:
    """One trial's plate wrench on the body in the lab frame (N, N m about ``p_LO_m``) and the heel markers."""

    def __init__(self, path: Path):
        with open(path, "rb") as f:
            reader = c3d.Reader(f)
            plate = reader.get("FORCE_PLATFORM")
            cal = plate.get("CAL_MATRIX").float_array.reshape(6, 6)
            corners_mm = plate.get("CORNERS").float_array.reshape(4, 3)
            origin_mm = plate.get("ORIGIN").float_array.reshape(3)
            self.rate_hz = float(reader.analog_rate)
            self.marker_rate_hz = float(reader.point_rate)
            labels = [s.strip() for s in reader.point_labels]
            frames = list(reader.read_frames())
        wrench = np.concatenate([a for _, _, a in frames], axis=1).T @ cal.T
        x, y = corners_mm[0] - corners_mm[1], corners_mm[0] - corners_mm[3]
        x, y = x / np.linalg.norm(x), y / np.linalg.norm(y)
        R_LP = np.column_stack([x, y, np.cross(x, y)])
        self.f_L_N = wrench[:, :3] @ R_LP.T
        self.m_LO_Nm = wrench[:, 3:] @ R_LP.T / 1000.0
        self.p_LO_m = (corners_mm.mean(axis=0) - R_LP @ origin_mm) / 1000.0
        points = np.array([p for _, p, _ in frames])
        self.p_heel_m = {}
        for side, name in (("r", "R.Heel.Bottom"), ("l", "L.Heel.Bottom")):
            xyz, residual = points[:, labels.index(name), :3], points[:, labels.index(name), 3]
            self.p_heel_m[side] = np.where(residual[:, None] < 0, np.nan, xyz / 1000.0)
        self.heel_height_m = {side: p[:, 1] for side, p in self.p_heel_m.items()}
        self.time_s = np.arange(len(self.f_L_N)) / self.rate_hz

    def filtered(self) -> tuple[np.ndarray, np.ndarray]:
        b, a = butter(4, CUTOFF_HZ / (self.rate_hz / 2))
        return filtfilt(b, a, self.f_L_N, axis=0), filtfilt(b, a, self.m_LO_Nm, axis=0)

    def event_filtered(self) -> tuple[np.ndarray, np.ndarray]:
        b, a = butter(2, EVENT_CUTOFF_HZ / (self.rate_hz / 2))
        return filtfilt(b, a, self.f_L_N, axis=0), filtfilt(b, a, self.m_LO_Nm, axis=0)

    def cop_minus_heel_x_m(self, side: str, sample: int) -> float:
        """Forward distance, m, of the centre of pressure (belt surface y = 0; 50 Hz wrench) from the heel marker."""
        f_N, m_Nm = (x[sample] for x in self.event_filtered())
        r_y = -self.p_LO_m[1]
        cop_x = self.p_LO_m[0] + (m_Nm[2] + r_y * f_N[0]) / f_N[1]
        return float(cop_x - self.p_heel_m[side][int(round(sample * self.marker_rate_hz / self.rate_hz)), 0])

    def sided_contacts(self) -> list[tuple[str, int, int]]:
        """(side, first, end) analog samples of each contact, the side by the lower heel at mid-contact."""
        b, a = butter(2, EVENT_CUTOFF_HZ / (self.rate_hz / 2))
        out = []
        for s, e in contacts(filtfilt(b, a, self.f_L_N[:, 1]), self.rate_hz):
            k = int(round((s + e) / 2 * self.marker_rate_hz / self.rate_hz))
            r, l = self.heel_height_m["r"][k], self.heel_height_m["l"][k]
            if np.isfinite(r) and np.isfinite(l) and abs(r - l) > 0.03:
                out.append(("r" if r < l else "l", s, e))
        return out


def write_external_loads(record: PlateRecord, sided: list[tuple[str, int, int]], directory: Path, stem: str) -> Path:
    """The GRF .mot (force at the sensor origin, moment about it, per foot) and its ExternalLoads .xml."""
    f_N, m_Nm = record.filtered()
    columns, names = [record.time_s], ["time"]
    for side in SIDES:
        mask = np.zeros(len(f_N), bool)
        for s_side, s, e in sided:
            if s_side == side:
                mask[s:e] = True
        for quantity, values in (("v", f_N * mask[:, None]), ("p", np.tile(record.p_LO_m, (len(f_N), 1))),
                                 ("m", m_Nm * mask[:, None])):
            for i, axis in enumerate("xyz"):
                names.append(f"ground_force_{side}_{quantity}{axis}" if quantity != "m"
                             else f"ground_torque_{side}_{axis}")
                columns.append(values[:, i])
    data = np.column_stack(columns)
    mot = directory / f"{stem}_grf.mot"
    header = f"{stem}_grf\nversion=1\nnRows={len(data)}\nnColumns={data.shape[1]}\ninDegrees=no\nendheader\n"
    with open(mot, "w") as f:
        f.write(header + "\t".join(names) + "\n")
        np.savetxt(f, data, fmt="%.6f", delimiter="\t")
    loads = osim.ExternalLoads()
    for side in SIDES:
        force = osim.ExternalForce()
        force.setName(f"grf_{side}")
        force.setAppliedToBodyName(f"calcn_{side}")
        force.setForceExpressedInBodyName("ground")
        force.setPointExpressedInBodyName("ground")
        force.setForceIdentifier(f"ground_force_{side}_v")
        force.setPointIdentifier(f"ground_force_{side}_p")
        force.setTorqueIdentifier(f"ground_torque_{side}_")
        loads.cloneAndAppend(force)
    loads.setDataFileName(str(mot))
    xml = directory / f"{stem}_grf.xml"
    loads.printToXML(str(xml))
    return xml


def write_filtered_coordinates(ik: dict[str, np.ndarray], directory: Path, stem: str,
                               cutoff_hz: float = CUTOFF_HZ) -> tuple[Path, dict]:
    """The IK coordinates (degrees) low-passed with the force's filter (IK adds frame-to-frame noise that the second
    derivative would amplify; 4th-order Butterworth, zero lag), as a .mot in degrees."""
    t = ik["time"]
    b, a = butter(4, cutoff_hz / (1.0 / np.mean(np.diff(t)) / 2))
    filtered = {k: (v if k == "time" else filtfilt(b, a, v)) for k, v in ik.items()}
    names = list(filtered)
    data = np.column_stack([filtered[k] for k in names])
    path = directory / f"{stem}_ik_filtered.mot"
    with open(path, "w") as f:
        f.write(f"Coordinates\nversion=1\nnRows={len(data)}\nnColumns={len(names)}\ninDegrees=yes\nendheader\n")
        f.write("\t".join(names) + "\n")
        np.savetxt(f, data, fmt="%.8f", delimiter="\t")
    return path, filtered


def inverse_dynamics(model_path: Path, ik_path: Path, loads_xml: Path, directory: Path, stem: str,
                     t0_s: float, t1_s: float) -> dict[str, np.ndarray]:
    tool = osim.InverseDynamicsTool()
    tool.setModelFileName(str(model_path))
    tool.setCoordinatesFileName(str(ik_path))
    tool.setExternalLoadsFileName(str(loads_xml))
    tool.setLowpassCutoffFrequency(-1.0)
    excluded = osim.ArrayStr()
    excluded.append("Muscles")
    tool.setExcludedForces(excluded)
    tool.setStartTime(t0_s)
    tool.setEndTime(t1_s)
    tool.setResultsDir(str(directory))
    tool.setOutputGenForceFileName(f"{stem}_id.sto")
    if not tool.run():
        raise RuntimeError(f"{stem}: InverseDynamicsTool failed")
    return read_mot(directory / f"{stem}_id.sto")


def ankle_static_moment_Nm(model_path: Path, ik: dict[str, np.ndarray], record: PlateRecord, side: str,
                           times_s: np.ndarray) -> np.ndarray:
    """Moment of the filtered plate wrench about the ankle axis (joint centre and axis in ground from the model's
    pose), sign as the ankle_angle generalized force that balances it: -(m_A . axis)."""
    model = osim.Model(str(model_path))
    state = model.initSystem()
    joint = model.getJointSet().get(f"ankle_{side}")
    if joint.getConcreteClassName() != "PinJoint":
        raise ValueError(f"{model_path}: ankle_{side} is a {joint.getConcreteClassName()}, expected a PinJoint")
    axis_F = np.array([0.0, 0.0, 1.0])   # a PinJoint turns about its joint frames' z axis
    f_N, m_Nm = record.filtered()
    coordinates = model.getCoordinateSet()
    names = [coordinates.get(i).getName() for i in range(coordinates.getSize())]
    out = []
    for t in times_s:
        for name in names:
            coord = coordinates.get(name)
            if coord.getMotionType() in (ROTATIONAL, TRANSLATIONAL):
                value = float(np.interp(t, ik["time"], ik[name]))
                coord.setValue(state, np.radians(value) if coord.getMotionType() == ROTATIONAL else value, False)
        model.realizePosition(state)
        frame = joint.getParentFrame()
        p_GA = frame.getPositionInGround(state)
        R_GF = frame.getTransformInGround(state).R()
        p_GA = np.array([p_GA.get(i) for i in range(3)])
        axis_G = np.array([[R_GF.get(i, j) for j in range(3)] for i in range(3)]) @ axis_F
        i = int(round(t * record.rate_hz))
        m_A = np.cross(record.p_LO_m - p_GA, f_N[i]) + m_Nm[i]
        out.append(-float(m_A @ axis_G))
    return np.array(out)


def strides(sided: list[tuple[str, int, int]], time_s: np.ndarray, side: str, t0_s: float, t1_s: float,
            edge_s: float = EDGE_S):
    """(onset, offset, next onset) in s of each stride of ``side`` inside [t0 + edge_s, t1 - edge_s] whose contacts
    (sample indices into ``time_s``) alternate with the other foot's."""
    out = []
    for k, (s_side, s, e) in enumerate(sided):
        if s_side != side:
            continue
        nxt = next((j for j in range(k + 1, len(sided)) if sided[j][0] == side), None)
        if nxt is None or nxt != k + 2 or sided[k + 1][0] == side:
            continue
        on, off, on_next = time_s[s], time_s[e], time_s[sided[nxt][1]]
        if t0_s + edge_s <= on and on_next <= t1_s - edge_s and on_next - on <= MAX_STRIDE_S:
            out.append((on, off, on_next))
    return out


def tracking_peaks(path: Path, mass_kg: float) -> dict[str, float]:
    """Fox's tracking torques (right leg, one stride from toe-off): peaks in the ids' directions, N m/kg."""
    torques = read_mot(path)
    return {k: float(np.max(sign * torques[f"{stem}_r_torque"]) / mass_kg)
            for k, (stem, sign, _) in MEASURES.items()}


def main(argv: list[str]) -> int:
    if len(argv) not in (2, 3):
        print(__doc__)
        return 2
    directory = Path(argv[1])
    work = Path(argv[2]) if len(argv) == 3 else Path(tempfile.mkdtemp(prefix="rbds_id_"))
    work.mkdir(parents=True, exist_ok=True)
    mass = masses_kg(directory / "participantInfo.csv")
    with open(directory / "participantInfo.csv", newline="") as f:
        strike = {row["FileName"].replace("static.c3d", ""): row for row in csv.DictReader(f)
                  if row["FileName"].endswith("static.c3d")}
    heel_cop_m = defaultdict(list)
    per_runner: dict[str, dict[str, list[float]]] = {t: defaultdict(list) for t in SPEEDS}
    curves: dict[str, dict[str, list[np.ndarray]]] = {t: defaultdict(list) for t in SPEEDS}
    n_strides, ankle_ratio, residual_bw, tracking_pairs = defaultdict(int), defaultdict(list), [], defaultdict(list)
    for c3d_path in sorted(directory.glob("RBDS*run*.c3d")):
        runner, trial = c3d_path.stem.split("run")
        stem = f"{runner}_{trial}"
        ik_path, model_path = directory / f"{stem}_ik_complex.mot", directory / f"{runner}_complex.osim"
        if not (ik_path.exists() and model_path.exists()):
            continue
        record = PlateRecord(c3d_path)
        sided = record.sided_contacts()
        # check (1): at 5 % of a rearfoot strike (the dataset's foot-strike index) the COP lies under the heel marker
        rear = [(side, s, e) for side, s, e in sided if strike[runner][f"{side.upper()}FSI{trial[1:]}"] == "Rearfoot"]
        if rear:
            heel_cop_m[trial].append(float(np.nanmedian(
                [record.cop_minus_heel_x_m(side, int(s + 0.05 * (e - s))) for side, s, e in rear])))
        filtered_path, ik = write_filtered_coordinates(read_mot(ik_path), work, stem)
        t0, t1 = float(ik["time"][0]), float(ik["time"][-1])
        loads = write_external_loads(record, sided, work, stem)
        moments = inverse_dynamics(model_path, filtered_path, loads, work, stem, t0, t1)
        t = moments["time"]
        weight_N = mass[runner] * G_M_S2
        residual_bw.append(float(np.mean(moments["pelvis_ty_force"])) / weight_N)
        values = defaultdict(list)
        stride_curves = defaultdict(list)
        for side in SIDES:
            side_strides = strides(sided, record.time_s, side, t0, t1)
            for on, off, on_next in side_strides:
                ts = np.linspace(on, on_next, 101)
                stance = ts <= off
                for k, (stem_name, sign, window) in MEASURES.items():
                    m = sign * np.interp(ts, t, moments[f"{stem_name}_{side}_moment"]) / mass[runner]
                    values[k].append(float(np.max(m[stance] if window == "stance" else m)))
                for k, (stem_name, sign) in CURVES.items():
                    m = np.interp(ts, t, moments[f"{stem_name}_{side}_moment"])
                    stride_curves[k].append(sign * m / mass[runner])
            # check (2) on the right leg's strides: ID ankle moment vs the plate wrench's quasi-static moment
            if side == "r" and side_strides:
                peaks = []
                for on, off, _ in side_strides:
                    ts = np.linspace(on, off, 51)
                    peaks.append(ts[np.argmax(-np.interp(ts, t, moments["ankle_angle_r_moment"]))])
                static = ankle_static_moment_Nm(model_path, ik, record, "r", np.array(peaks))
                dynamic = np.interp(peaks, t, moments["ankle_angle_r_moment"])
                ankle_ratio[trial].append(float(np.median(dynamic / static)))
        n_strides[trial] += len(values["peak_knee_extension_moment_Nm_kg"])
        if not values:
            print(f"{stem}: no complete stride inside the IK window")
            continue
        for k, v in values.items():
            per_runner[trial][k].append(float(np.median(v)))
        for k, cs in stride_curves.items():
            curves[trial][k].append(np.median(cs, axis=0))
        tracking = directory / f"{runner}run{trial}_marker_tracking_torques.sto"
        if tracking.exists():
            for k, v in tracking_peaks(tracking, mass[runner]).items():
                tracking_pairs[k].append((per_runner[trial][k][-1], v))
        print(f"{stem}: {len(values['peak_knee_extension_moment_Nm_kg'])} strides, "
              + ", ".join(f"{k.split('_moment')[0][5:]} {np.median(v):.2f}" for k, v in values.items()))
    print(f"mean vertical pelvis residual over each window / BW: {np.mean(residual_bw):+.3f} "
          f"(range {np.min(residual_bw):+.3f} .. {np.max(residual_bw):+.3f})")
    for trial in SPEEDS:
        r = np.array(ankle_ratio[trial])
        print(f"{trial}: ankle ID moment / quasi-static plate-wrench moment at the ankle peak, runner medians "
              f"{r.mean():.3f} +- {r.std(ddof=1):.3f} (n = {len(r)})")
    for trial in SPEEDS:
        d = np.array(heel_cop_m[trial])
        print(f"{trial}: COP - heel marker (forward) at 5 % of rearfoot-strike contacts, runner medians "
              f"{d.mean():+.3f} +- {d.std(ddof=1):.3f} m (n = {len(d)})")
    for k, pairs in tracking_pairs.items():
        ours, theirs = np.array(pairs).T
        print(f"T35 {k}: ours {ours.mean():.2f} +- {ours.std(ddof=1):.2f}, Fox tracking {theirs.mean():.2f} +- "
              f"{theirs.std(ddof=1):.2f}, r = {np.corrcoef(ours, theirs)[0, 1]:.2f} (n = {len(ours)})")
    entries, out_curves = [], []
    for trial, speed in SPEEDS.items():
        population = f"{len(per_runner[trial]['peak_knee_extension_moment_Nm_kg'])} recreational runners " \
                     f"(RBDS001-028), treadmill {speed} m/s, own shoes"
        ratio = np.array(ankle_ratio[trial])
        heel = np.array(heel_cop_m[trial])
        for k, v in per_runner[trial].items():
            v = np.array(v)
            entries.append(toml_blocks.measure(
                k, speed, float(v.mean()), float(v.std(ddof=1)), len(v), population, CITATION,
                f"internal net moment / body mass by inverse dynamics; GRF and markers both low-passed at 10 Hz; "
                f"both legs, {n_strides[trial]} strides in all; runner median over strides, mean and SD over runners; "
                f"check: ankle moment / quasi-static plate-wrench moment at its peak = {ratio.mean():.3f} "
                f"+- {ratio.std(ddof=1):.3f}; COP - heel marker at 5 % of the {len(heel)} rearfoot strikers' contacts "
                f"{heel.mean():+.3f} +- {heel.std(ddof=1):.3f} m; see derive/rbds2017_moments.py"))
        for k, cs in curves[trial].items():
            cs = np.array(cs)
            out_curves.append(toml_blocks.curve(
                k, "stride", speed, np.linspace(0, 100, 101), cs.mean(axis=0), cs.std(axis=0, ddof=1), len(cs),
                CITATION, "stride from foot strike (force plate) to the same foot's next strike, both legs; internal "
                          "net moment / body mass (extension and plantar flexion positive); runner median curve, "
                          "mean and SD over runners; see derive/rbds2017_moments.py"))
    toml_blocks.replace_section(toml_blocks.VALIDATION_DIR / "running.toml", OWNER, "\n".join(entries))
    toml_blocks.replace_section(toml_blocks.VALIDATION_DIR / "running_curves.toml", OWNER, "\n".join(out_curves))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
