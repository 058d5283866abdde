"""Writing results for other tools: OpenSim ``.mot`` motion files (degrees, with a header OpenSim
accepts) and a self-contained HTML replay of the Meshcat recording. Files are written atomically
and never replace an existing file unless asked."""

from __future__ import annotations
from dataclasses import dataclass
from pathlib import Path
import numpy as np
from drake_runner.errors import InputError
from drake_runner.files import check_writable, file_replaced_when_complete

TRANSLATIONS = ("base_x", "base_y", "base_z")     # metres in the .mot; every other coordinate is an angle


def check_file_target(path: Path, force: bool) -> None:
    """Refuse an existing file unless ``force``; never replace a directory."""
    if path.is_dir():
        raise InputError(f"{path}: is a directory; give a file name")
    if path.exists() and not force:
        raise InputError(f"{path}: already exists; choose another file or pass --force to replace it")
    check_writable(path)


def write_text_atomically(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it into place."""
    with file_replaced_when_complete(path) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")


# -- OpenSim .mot ---------------------------------------------------------------------------------
def mot_text(solution, name: str | None = None) -> str:
    """The ``.mot`` text of ``solution`` (rows = samples of ``t_s``; columns ``time`` + coordinates)."""
    names = list(solution.position_names)
    q = np.array(solution.q, dtype=float)
    angle = np.array([n not in TRANSLATIONS for n in names])
    q[:, angle] = np.degrees(q[:, angle])
    table = np.column_stack([solution.t_s, q])
    title = name or solution.summary.name
    lines = [title, "version=1", f"nRows={table.shape[0]}", f"nColumns={table.shape[1]}", "inDegrees=yes",
             "endheader", "\t".join(["time"] + names)]
    lines += ["\t".join(f"{v:.12g}" for v in row) for row in table]
    return "\n".join(lines) + "\n"


def write_mot(solution, path: str | Path, *, force: bool = False, name: str | None = None) -> Path:
    """Write ``solution`` as an OpenSim ``.mot`` file at ``path`` (refuses an existing file unless
    ``force``). Returns the path."""
    path = Path(path)
    check_file_target(path, force)
    write_text_atomically(path, mot_text(solution, name))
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
    from drake_runner.results.playback import record_playback

    recording = record_playback(solution, meshcat, strides=strides, time_scale=time_scale)
    return recording.meshcat.StaticHtml()


def write_html(solution, path: str | Path, *, force: bool = False, strides: int = 3, time_scale: float = 1.0,
               meshcat=None) -> Path:
    path = Path(path)
    check_file_target(path, force)
    write_text_atomically(path, html_text(solution, strides=strides, time_scale=time_scale, meshcat=meshcat))
    return path
