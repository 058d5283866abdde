"""``drake-runner export DIR (--html FILE | --mot FILE) [--force]``: hand a result on.

- ``--html FILE``: Meshcat's ``StaticHtml()`` of the playback recording (the stride repeated
  ``--strides`` times, ``--time-scale``): one self-contained file that autoplays and loops offline.
- ``--mot FILE``: the stride's coordinates as an OpenSim motion file (:func:`write_mot`): header
  ``<name>``, ``version=1``, ``nRows=``, ``nColumns=``, ``inDegrees=yes``, ``endheader``, then a
  tab-separated table ``time`` + one column per coordinate (``position_names``: ``base_x`` …);
  rotations in degrees, the three base translations in metres. :func:`read_mot` reads one back.

An existing FILE is refused unless ``--force``; files are written to a temporary file beside the
target and renamed into place (an interrupted export leaves no half-written file).
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_runner.errors import InputError

TRANSLATIONS = ("base_x", "base_y", "base_z")     # metres in the .mot; every other coordinate is an angle


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("export", help="export a results directory as a self-contained HTML replay "
                                             "and/or an OpenSim .mot motion file")
    p.add_argument("dir", metavar="DIR", help="results directory (from drake-runner solve)")
    p.add_argument("--html", metavar="FILE", default=None, help="write Meshcat's static HTML replay here")
    p.add_argument("--mot", metavar="FILE", default=None, help="write an OpenSim .mot motion file here")
    p.add_argument("--force", action="store_true", help="replace existing FILE(s)")
    p.add_argument("--strides", type=int, default=3, metavar="N", help="strides in the HTML replay (default 3)")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="S",
                   help="HTML replay speed: 1 real time, 0.25 four times slower (default 1)")
    p.set_defaults(run=run)


def check_file_target(path: Path, force: bool) -> None:
    """Refuse an existing file unless ``force``; never replace a directory."""
    if path.is_dir():
        raise InputError(f"{path}: is a directory; give a file name")
    if path.exists() and not force:
        raise InputError(f"{path}: already exists; choose another file or pass --force to replace it")


def _write_atomically(path: Path, text: str) -> None:
    path.absolute().parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.partial-", dir=path.absolute().parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


# -- OpenSim .mot ---------------------------------------------------------------------------------
def mot_text(solution, name: str | None = None) -> str:
    """The ``.mot`` text of ``solution`` (rows = samples of ``t_s``; columns ``time`` + coordinates)."""
    names = list(solution.position_names)
    q = np.array(solution.q, dtype=float)
    angle = np.array([n not in TRANSLATIONS for n in names])
    q[:, angle] = np.degrees(q[:, angle])
    table = np.column_stack([solution.t_s, q])
    title = name or str(solution.summary.get("name", "drake_runner"))
    lines = [title, "version=1", f"nRows={table.shape[0]}", f"nColumns={table.shape[1]}", "inDegrees=yes",
             "endheader", "\t".join(["time"] + names)]
    lines += ["\t".join(f"{v:.12g}" for v in row) for row in table]
    return "\n".join(lines) + "\n"


def write_mot(solution, path: str | Path, *, force: bool = False, name: str | None = None) -> Path:
    """Write ``solution`` as an OpenSim ``.mot`` file at ``path`` (refuses an existing file unless
    ``force``). Returns the path."""
    path = Path(path)
    check_file_target(path, force)
    _write_atomically(path, mot_text(solution, name))
    return path


@dataclass
class MotFile:
    """A parsed ``.mot``: ``header`` (the ``key=value`` lines, plus ``name``), ``columns`` (``time``
    first), ``data`` (nRows × nColumns, as written: degrees when ``in_degrees``)."""

    header: dict[str, str]
    columns: list[str]
    data: np.ndarray

    @property
    def in_degrees(self) -> bool:
        return self.header.get("inDegrees", "no").strip().lower() == "yes"

    @property
    def time(self) -> np.ndarray:
        return self.data[:, 0]

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def coordinates_si(self) -> tuple[list[str], np.ndarray]:
        """Coordinate names and values (rows × coordinates) in radians / metres."""
        names = self.columns[1:]
        values = self.data[:, 1:].copy()
        if self.in_degrees:
            angle = np.array([n not in TRANSLATIONS for n in names])
            values[:, angle] = np.radians(values[:, angle])
        return names, values


def read_mot(path: str | Path) -> MotFile:
    """Parse an OpenSim ``.mot`` / ``.sto`` file (header up to ``endheader``, then a whitespace- or
    tab-separated table with a column-name row); checks ``nRows`` / ``nColumns`` when given."""
    path = Path(path)
    lines = path.read_text(encoding="utf-8").splitlines()
    try:
        end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise InputError(f"{path}: no 'endheader' line: not an OpenSim motion file") from None
    header: dict[str, str] = {}
    for i, line in enumerate(lines[:end]):
        if "=" in line:
            key, _, value = line.partition("=")
            header[key.strip()] = value.strip()
        elif i == 0:
            header["name"] = line.strip()
    columns = lines[end + 1].split("\t") if "\t" in lines[end + 1] else lines[end + 1].split()
    columns = [c.strip() for c in columns]
    rows = [line for line in lines[end + 2:] if line.strip()]
    data = np.array([[float(v) for v in line.split()] for line in rows], dtype=float).reshape(len(rows), -1)
    if data.size and data.shape[1] != len(columns):
        raise InputError(f"{path}: {data.shape[1]} values per row but {len(columns)} column names")
    for key, actual in (("nRows", data.shape[0]), ("nColumns", len(columns))):
        if key in header and int(header[key]) != actual:
            raise InputError(f"{path}: {key}={header[key]} but the table has {actual}")
    return MotFile(header, columns, data)


# -- HTML ------------------------------------------------------------------------------------------
def html_text(solution, *, strides: int = 3, time_scale: float = 1.0, meshcat=None) -> str:
    """Meshcat's self-contained static HTML of the playback recording."""
    from drake_runner.playback import record_playback

    recording = record_playback(solution, meshcat, strides=strides, time_scale=time_scale)
    return recording.meshcat.StaticHtml()


def write_html(solution, path: str | Path, *, force: bool = False, strides: int = 3, time_scale: float = 1.0,
               meshcat=None) -> Path:
    path = Path(path)
    check_file_target(path, force)
    _write_atomically(path, html_text(solution, strides=strides, time_scale=time_scale, meshcat=meshcat))
    return path


def run(args) -> int:
    from drake_runner.solution import RunningSolution

    if args.html is None and args.mot is None:
        raise InputError("export: give --html FILE and/or --mot FILE")
    if args.strides < 1:
        raise InputError(f"--strides {args.strides}: must be an integer ≥ 1")
    if not (args.time_scale > 0 and math.isfinite(args.time_scale)):
        raise InputError(f"--time-scale {args.time_scale}: must be a finite number > 0")
    targets = [Path(p) for p in (args.html, args.mot) if p is not None]
    if len(targets) == 2 and targets[0].absolute() == targets[1].absolute():
        raise InputError(f"{targets[0]}: --html and --mot name the same file")
    for target in targets:                  # check all before writing any
        check_file_target(target, args.force)
    solution = RunningSolution.load(args.dir)
    if args.mot is not None:
        write_mot(solution, args.mot, force=args.force)
        print(f"wrote {args.mot} ({len(solution.t_s)} rows, {len(solution.position_names)} coordinates, degrees)")
    if args.html is not None:
        write_html(solution, args.html, force=args.force, strides=args.strides, time_scale=args.time_scale)
        print(f"wrote {args.html} (self-contained Meshcat replay, {args.strides} stride(s))")
    return 0
