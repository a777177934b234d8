"""Observation CSV in, model JSON out (../shared/spec/formats.md), with strict input checks."""

import csv
import json
import math
import os
import tempfile

import numpy as np

from apo_contacts.errors import InputError

OBS_COLUMNS = ("t", "x", "y", "theta")


def read_observations(path):
    """Read ``t,x,y,theta`` rows (extra columns ignored) -> (t (N,), poses (N, 3)).

    Raises InputError naming the file, the line and the problem: missing header columns,
    non-numeric or non-finite values, time not strictly increasing, an empty log.
    """
    try:
        f = open(path, newline="", encoding="utf-8")
    except OSError as e:
        raise InputError(path, None, f"cannot read observations ({e.strerror})") from None
    with f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise InputError(path, "line 1", "empty file (expected header t,x,y,theta)") from None
        except csv.Error as e:
            raise InputError(path, "line 1", f"malformed CSV ({e})") from None
        header = [h.strip() for h in header]
        if tuple(header[:4]) != OBS_COLUMNS:
            raise InputError(path, "line 1", f"header must start with t,x,y,theta (found {','.join(header[:4])})")
        rows = []
        try:
            for line_no, row in enumerate(reader, start=2):
                if not row or all(not c.strip() for c in row):
                    continue
                if len(row) < 4:
                    raise InputError(path, f"line {line_no}", f"expected at least 4 columns, found {len(row)}")
                values = []
                for name, cell in zip(OBS_COLUMNS, row[:4], strict=True):
                    try:
                        v = float(cell)
                    except ValueError:
                        raise InputError(path, f"line {line_no}", f"{name} is not a number: {cell.strip()!r}") from None
                    if not math.isfinite(v):
                        raise InputError(path, f"line {line_no}", f"{name} is not finite ({cell.strip()})")
                    values.append(v)
                if rows and values[0] <= rows[-1][0]:
                    raise InputError(
                        path, f"line {line_no}", f"t={values[0]:g} is not after the previous row's t={rows[-1][0]:g}"
                    )
                rows.append(values)
        except csv.Error as e:
            raise InputError(path, f"line {reader.line_num}", f"malformed CSV ({e})") from None
    if not rows:
        raise InputError(path, "line 2", "no observations (the log is empty)")
    data = np.array(rows, dtype=float)
    return data[:, 0], data[:, 1:4]


def write_observations(path, t, poses, extra=None):
    """Write the observation CSV (extra: dict name -> (N,) column appended after theta)."""
    extra = extra or {}
    names = list(OBS_COLUMNS) + list(extra)
    cols = [np.asarray(t)] + [np.asarray(poses)[:, k] for k in range(3)] + [np.asarray(v) for v in extra.values()]

    def write(f):
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        for row in zip(*cols, strict=True):
            w.writerow([repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in row])

    atomic_write(path, write, newline="")


def write_json(path, data):
    """Write JSON atomically (a temp file in the same folder, then rename)."""
    atomic_write(path, lambda f: (json.dump(data, f, indent=1), f.write("\n")))


def write_text(path, text):
    """Write text atomically (see atomic_write)."""
    atomic_write(path, lambda f: f.write(text), newline="\n")


def atomic_write(path, writer, newline=None, binary=False):
    """Call writer(file) on a temp file next to path and rename it over path only on success."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=folder)
    try:
        with (os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8", newline=newline)) as f:
            writer(f)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
