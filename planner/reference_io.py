"""Read and write the reference implementation's planner output: `<name>.txt` plus two JSON companions (SPEC 1.1).

`<name>.txt` is CSV `x, y, z, sid, fid` in planner units (pu); metres = pu × scale (0.034 for the paper's shapes).
`<name>_localizer.json` holds swarm-tree links keyed by fid, `<name>_intra_localizer.json` the FLS-tree parents.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from planner.layout import Layout
from planner.plan import NO_FLS, Plan
from swarical.errors import UserError
from swarical.files import atomic_output


def companion_paths(txt_path: str | os.PathLike[str]) -> tuple[Path, Path]:
    """(localizer JSON, intra-localizer JSON) beside a reference `.txt`."""
    p = Path(txt_path)
    stem = p.with_suffix("")
    return Path(f"{stem}_localizer.json"), Path(f"{stem}_intra_localizer.json")


def read_reference_plan(txt_path: str | os.PathLike[str], scale: float) -> Layout:
    """Import a reference plan (fid = column 5, sid = column 4, positions × `scale` in metres) with its JSON order."""
    txt = Path(txt_path)
    localizer_path, intra_path = companion_paths(txt)
    table = _read_table(txt)
    n = table.shape[0]
    fid = _integral_column(table[:, 4], txt, "fid (column 5)")
    sid = _integral_column(table[:, 3], txt, "swarm id (column 4)")
    if not np.array_equal(np.sort(fid), np.arange(n)):
        raise UserError(f"{txt}: column 5 (fid) must be a permutation of 0…{n - 1}")
    swarm_count = int(sid.max()) + 1
    if sid.min() < 0 or np.bincount(sid, minlength=swarm_count).min() == 0:
        raise UserError(f"{txt}: column 4 (swarm id) must use every id 0…{swarm_count - 1}")
    positions = np.empty((n, 3))
    positions[fid] = table[:, :3] * scale
    swarm = np.empty(n, dtype=np.int32)
    swarm[fid] = sid

    parent = np.full(n, NO_FLS, dtype=np.int32)
    intra = _read_json_object(intra_path)
    children = [_fid_key(key, intra_path, n) for key in intra]
    for child, key in zip(children, intra, strict=True):
        parent[child] = _fid_value(intra[key], intra_path, key, n)

    anchor = np.full(n, NO_FLS, dtype=np.int32)
    swarm_parent = np.full(swarm_count, NO_FLS, dtype=np.int32)
    primaries = []
    localizer = _read_json_object(localizer_path)
    for key, links in localizer.items():
        fls = _fid_key(key, localizer_path, n)
        if not isinstance(links, list):
            raise UserError(f"{localizer_path}: entry '{key}' must be a list of [fid, sid-or-null] pairs")
        for link in links:
            if not (isinstance(link, list) and len(link) == 2):
                raise UserError(f"{localizer_path}: entry '{key}' holds {link!r}, expected [fid, sid-or-null]")
            if link[1] is None:
                continue
            anchor[fls] = _fid_value(link[0], localizer_path, key, n)
            if link[1] != swarm[fls]:
                raise UserError(f"{localizer_path}: entry '{key}' says FLS {fls} is the primary of swarm {link[1]}, "
                                f"but {txt.name} puts it in swarm {swarm[fls]}")
            swarm_parent[swarm[fls]] = swarm[anchor[fls]]
            primaries.append(fls)
    return Layout(positions=positions, dark=np.zeros(n, dtype=bool), swarm=swarm, parent=parent, anchor=anchor,
                  swarm_parent=swarm_parent, fls_link_order=np.array(children, dtype=np.int64),
                  swarm_link_order=np.array(primaries, dtype=np.int64))


def write_reference_plan(plan: Plan, txt_path: str | os.PathLike[str], scale: float) -> None:
    """Export a plan in the reference's format (rows in fid order, pu = metres / `scale`), all three files atomic."""
    localizer_path, intra_path = companion_paths(txt_path)
    fids = np.arange(plan.fls_count)
    table = np.column_stack([plan.positions / scale, plan.swarm, fids])
    intra = {str(c): int(plan.parent[c]) for c in fids if plan.parent[c] != NO_FLS}
    localizer: dict[str, list] = {}
    for primary in plan.primaries[1:]:
        anchor = int(plan.anchor[primary])
        localizer.setdefault(str(primary), []).append([anchor, int(plan.swarm[primary])])
        localizer.setdefault(str(anchor), []).append([int(primary), None])
    with atomic_output(txt_path) as tmp_txt, atomic_output(localizer_path) as tmp_loc, \
            atomic_output(intra_path) as tmp_intra:
        np.savetxt(tmp_txt, table, delimiter=",", fmt="%.18e")
        tmp_loc.write_text(json.dumps(localizer))
        tmp_intra.write_text(json.dumps(intra))


def _read_table(txt: Path) -> np.ndarray:
    try:
        table = np.loadtxt(txt, delimiter=",", ndmin=2)
    except FileNotFoundError:
        raise UserError(f"{txt}: no such file") from None
    except (OSError, ValueError) as exc:
        raise UserError(f"{txt}: not a reference plan table (CSV x, y, z, sid, fid): {exc}") from None
    if table.shape[0] == 0 or table.shape[1] != 5:
        raise UserError(f"{txt}: expected 5 comma-separated columns x, y, z, sid, fid, got {table.shape[1]} "
                        f"columns in {table.shape[0]} rows")
    bad = np.flatnonzero(~np.isfinite(table).all(axis=1))
    if bad.size:
        raise UserError(f"{txt}: line {int(bad[0]) + 1} holds a NaN or infinite value")
    return table


def _integral_column(column: np.ndarray, txt: Path, what: str) -> np.ndarray:
    as_int = np.rint(column).astype(np.int64)
    bad = np.flatnonzero(as_int != column)
    if bad.size:
        raise UserError(f"{txt}: line {int(bad[0]) + 1}: {what} must be an integer, got {column[bad[0]]}")
    return as_int


def _read_json_object(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(f"{path}: missing (a reference plan needs both JSON companions beside its .txt)") from None
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: not readable JSON ({exc})") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a JSON object keyed by fid")
    return data


def _fid_key(key: str, path: Path, n: int) -> int:
    try:
        value = int(key)
    except ValueError:
        raise UserError(f"{path}: key {key!r} is not an FLS id") from None
    if not 0 <= value < n:
        raise UserError(f"{path}: key {key!r} is not an FLS id in 0…{n - 1}")
    return value


def _fid_value(value: object, path: Path, key: str, n: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value < n:
        raise UserError(f"{path}: entry '{key}' refers to {value!r}, not an FLS id in 0…{n - 1}")
    return value
