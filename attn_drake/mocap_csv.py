"""Joint-position CSV reader (the KTH handover CSV is one): columns per joint, one row a frame.

The first line names the columns: a time column `t` or `time` (s; or none, then `fps` is
needed), and per joint `[<person>_]<joint>_x`, `_y`, `_z` (case of x/y/z free). `person` is the
column prefix of a file holding several people (KTH: `giver` / `taker`); "" for none, or the
only person of a file. Which joint is which point of ours: `attn_drake.mocap_joints`. Where the
map names frame joints (KTH: hip and head quaternions `_qx, _qy, _qz, _qw`), the facing and
gaze come from them; otherwise the caller derives them from positions. Values stay in the
file's units and axes (`attn_drake.mocap.build_track` converts).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from attn_drake.mocap_joints import FRAMES, MocapError, resolve

TIME_COLUMNS = ("t", "time", "time_s")
_AXIS = re.compile(r"^(.+)_([xyzXYZ])$")


def check_file(path: Path, field: str) -> None:
    """A MocapError of `field` unless `path` is a readable file."""
    if not path.is_file():
        raise MocapError(field, f"{path}: {'is a folder' if path.is_dir() else 'no such file'}")


def _first_line(path: Path, field: str) -> str:
    try:
        with open(path) as f:
            return f.readline().strip()
    except UnicodeDecodeError:
        raise MocapError(field, f"{path}: not a text ({field.upper()}) file") from None


def _joints(header: list[str], prefix: str) -> set[str]:
    """Joints with all of _x, _y, _z columns (prefix `prefix_` removed)."""
    seen: dict[str, set] = {}
    for name in header:
        if prefix and not name.startswith(prefix + "_"):
            continue
        m = _AXIS.match(name[len(prefix) + 1 :] if prefix else name)
        if m:
            seen.setdefault(m.group(1), set()).add(m.group(2).lower())
    return {j for j, axes in seen.items() if axes == {"x", "y", "z"}}


def _prefixes(header: list[str]) -> list[str]:
    return sorted({n.split("_", 1)[0] for n in header if "_" in n and _AXIS.match(n)})


def read_csv(path, person: str = "", joint_map="auto", fps: float = 0.0) -> dict:
    """The recording as {times, points, facing, gaze, map} in file units and axes; a file that
    is not one is a MocapError naming the field (`csv`, `person`, `fps`) and the file."""
    path = Path(path)
    check_file(path, "csv")
    first = _first_line(path, "csv")
    if first.split()[:1] == ["HIERARCHY"]:
        raise MocapError(
            "csv",
            f"{path}: is a BVH file (it starts with HIERARCHY), not a KTH handover or "
            "joint-position CSV: give it as bvh:",
        )
    header = [name.strip().strip('"') for name in first.split(",")]
    col = {name: i for i, name in enumerate(header)}
    where = f"{path}" + (f" ({person}_ columns)" if person else "")
    try:
        name, chosen = resolve(joint_map, _joints(header, person), where, "columns")
    except MocapError:
        raise
    except ValueError as error:
        people = []  # who else the file holds: the prefixes (and "" for none) that resolve
        for p in ["", *_prefixes(header)]:
            if p != person:
                try:
                    people.append((p, resolve(joint_map, _joints(header, p), where, "columns")))
                except ValueError:
                    pass
        if not person and len(people) == 1:  # the only person of the file
            person, (name, chosen) = people[0]
        elif people:
            who = ", ".join(p or "'' (no prefix)" for p, _ in people)
            raise MocapError(
                "person",
                f"{path}: {'holds' if not person else f'has no {person}_ columns; it holds'} the "
                f"people {who} (column prefixes): set person: to one of them",
            ) from None
        else:
            raise _columns_error(path, error, header) from None
    pre = person + "_" if person else ""
    time_col = next((c for c in header if c.lower() in TIME_COLUMNS), None)
    if time_col is None and not fps > 0.0:
        raise MocapError("fps", f"{path}: no time column (t or time): set fps: (frames per s)")
    names = [f"{pre}{chosen[p]}_{a}" for p in chosen for a in "xyz"]
    lookup = {n.lower(): i for n, i in col.items()}
    cols = [col.get(n, lookup.get(n.lower())) for n in names]
    frames = FRAMES.get(name, {})
    quat_cols = {}
    for key in ("facing", "gaze"):
        if key in frames:
            qn = [f"{pre}{frames[key]}_q{c}" for c in "xyzw"]
            if all(n in col for n in qn):
                quat_cols[key] = [col[n] for n in qn]
    used = ([col[time_col]] if time_col else []) + cols + sum(quat_cols.values(), [])
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, usecols=used)
    except ValueError as error:
        raise MocapError("csv", f"{path}: {error}") from None
    if data.shape[0] < 2:
        raise MocapError("csv", f"{path}: needs at least 2 rows of numbers")
    if not np.isfinite(data).all():
        row = int(np.argmax(~np.isfinite(data).all(axis=1)))
        raise MocapError("csv", f"{path}: line {row + 2} has a value that is not a finite number")
    k = 1 if time_col else 0
    times = np.arange(len(data)) / fps if fps > 0.0 else data[:, 0]
    if not np.all(np.diff(times) > 0.0):
        raise MocapError("csv", f"{path}: the times {time_col} must increase from row to row")
    points = {p: data[:, k + 3 * i : k + 3 * i + 3] for i, p in enumerate(chosen)}
    out = {"times": times, "points": points, "facing": None, "gaze": None, "map": name}
    k += 3 * len(chosen)
    forward = np.array(frames.get("forward", (0.0, 0.0, 0.0)))
    for key in quat_cols:
        out[key] = rotate(data[:, k : k + 4], forward)
        k += 4
    return out


def _columns_error(path: Path, error: ValueError, header: list[str]) -> MocapError:
    text = str(error).split(": ", 1)[-1]
    columns = ", ".join(header[:12]) + (", ..." if len(header) > 12 else "")
    return MocapError(
        "csv",
        f"{path}: not a KTH handover or joint-position CSV: {text}; its columns: {columns}; the "
        "first line must name t (or time) and [<person>_]<joint>_x, _y, _z per joint",
    )


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotates vector v by unit quaternions q (..., 4) in (x, y, z, w) order."""
    xyz, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(xyz, v)
    return v + w * t + np.cross(xyz, t)
