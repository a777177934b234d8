"""Observation CSV in, model JSON out (../shared/spec/formats.md), with strict input checks."""

import csv
import io
import json
import math
from array import array
from dataclasses import dataclass

import numpy as np

from apo_contacts.errors import InputError
from apo_contacts.inputs.values import MAX_COORD_M
from apo_contacts.outputs import atomic_write

OBS_COLUMNS = ("t", "x", "y", "theta")


@dataclass(frozen=True)
class LogLimits:
    """Input-level limits of an observation log (raise them with ``apo model`` options).

    The engine's cost grows with the number of observations; a log past these is refused up
    front in the time it takes to read it, not modeled for minutes and gigabytes.
    """

    max_observations: int = 50_000  # about 28 min at 30 Hz
    max_rate_hz: float = 1000.0  # median frame rate; pose trackers run at 30 Hz to 1 kHz


WRAP_TOL_RAD = 0.35  # a theta step this close to a multiple of 2 pi (and over pi) is a wrap
MAX_THETA_RAD = 1e4  # |theta| beyond this is garbage, not turns
MAX_TIME_S = 1e12  # ~31700 years: also keeps t (ns) inside int64 for the bag tools


@dataclass
class ObservationLog:
    """A checked log: times (N,), poses (N, 3), and how many 2 pi wraps were undone."""

    t: np.ndarray
    poses: np.ndarray
    wraps: int = 0


def read_observations(path, limits=None):
    """Read ``t,x,y,theta`` rows (extra columns ignored) -> (t (N,), poses (N, 3)).

    See read_log (the same checks; theta wraps undone)."""
    log = read_log(path, limits)
    return log.t, log.poses


def read_log(path, limits=None):
    """Read and check an observation CSV -> ObservationLog.

    Raises InputError naming the file, the line and the problem: unreadable or non-UTF-8
    bytes, missing header columns, non-numeric or non-finite values, time not strictly
    increasing, an empty log, more rows or a higher rate than ``limits``, theta jumps
    that are neither motion nor a 2 pi wrap (see check_log).
    """
    from apo_contacts.inputs.files import read_text

    limits = limits or LogLimits()
    text = read_text(path, "observations")
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = next(reader)
    except StopIteration:
        raise InputError(path, "line 1", "empty file (expected header t,x,y,theta)") from None
    except csv.Error as e:
        raise InputError(path, "line 1", f"malformed CSV ({e})") from None
    header = [h.strip() for h in header]
    if tuple(header[:4]) != OBS_COLUMNS:
        raise InputError(path, "line 1", f"header must start with t,x,y,theta (found {','.join(header[:4])[:60]})")
    cols, lines = [array("d") for _ in OBS_COLUMNS], array("q")
    last_t = None
    try:
        for row in reader:
            line_no = reader.line_num
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) < 4:
                raise InputError(path, f"line {line_no}", f"expected at least 4 columns, found {len(row)}")
            if len(lines) >= limits.max_observations:
                raise InputError(path, f"line {line_no}", f"more than {limits.max_observations} observations "
                                                          "(raise the limit with --max-observations)")
            values = []
            for name, cell in zip(OBS_COLUMNS, row[:4], strict=True):
                try:
                    v = float(cell)
                except ValueError:
                    raise InputError(path, f"line {line_no}", f"{name} is not a number: {cell.strip()[:24]!r}") from None
                if not math.isfinite(v):
                    raise InputError(path, f"line {line_no}", f"{name} is not finite ({cell.strip()[:24]})")
                values.append(v)
            if last_t is not None and values[0] <= last_t:
                raise InputError(
                    path, f"line {line_no}", f"t={values[0]:g} is not after the previous row's t={last_t:g}"
                )
            last_t = values[0]
            for col, x in zip(cols, values, strict=True):
                col.append(x)
            lines.append(line_no)
    except csv.Error as e:
        raise InputError(path, f"line {reader.line_num}", f"malformed CSV ({e})") from None
    if not lines:
        raise InputError(path, "line 2", "no observations (the log is empty)")
    t, poses = np.frombuffer(cols[0]), np.column_stack([np.frombuffer(c) for c in cols[1:]])
    return check_log(t, poses, path, limits, lambda i: f"line {lines[i]}")


def check_log(t, poses, source, limits=None, places=None):
    """The rules of an observation log, for any reader (a CSV, a bag's pose topic).

    t (N,) [s] strictly increasing and finite, poses (N, 3) finite within bounds; at most
    ``limits.max_observations`` rows at a median rate up to ``limits.max_rate_hz``; a theta
    step over pi that is a multiple of 2 pi within WRAP_TOL_RAD is unwrapped (counted in
    ``wraps``), any other is refused. ``places`` (a list, or a function of the row index) names
    each row in messages (default "row i").
    Returns an ObservationLog (poses unwrapped, a copy).
    """
    limits = limits or LogLimits()
    t = np.asarray(t, dtype=float).reshape(-1)
    poses = np.array(poses, dtype=float).reshape(-1, 3)
    if places is None:
        place = lambda i: f"row {i}"  # noqa: E731
    else:
        place = places if callable(places) else places.__getitem__
    if len(t) == 0:
        raise InputError(source, None, "no observations (the log is empty)")
    if len(t) > limits.max_observations:
        raise InputError(source, None, f"{len(t)} observations, more than {limits.max_observations} "
                                       "(raise the limit with --max-observations)")
    names = ("x", "y", "theta")
    bad = ~np.isfinite(t)
    if bad.any():
        raise InputError(source, place(int(np.argmax(bad))), "t is not finite")
    bad = ~np.all(np.isfinite(poses), axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        j = int(np.argmax(~np.isfinite(poses[i])))
        raise InputError(source, place(i), f"{names[j]} is not finite")
    bad = np.abs(t) > MAX_TIME_S
    if bad.any():
        raise InputError(source, place(int(np.argmax(bad))), f"|t| is beyond {MAX_TIME_S:g} s")
    bound = np.array([MAX_COORD_M, MAX_COORD_M, MAX_THETA_RAD])
    bad = np.any(np.abs(poses) > bound, axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        j = int(np.argmax(np.abs(poses[i]) > bound))
        raise InputError(source, place(i), f"|{names[j]}| = {abs(poses[i, j]):.3g} is beyond {bound[j]:g}")
    dt = np.diff(t)
    bad = dt <= 0
    if bad.any():
        i = int(np.argmax(bad)) + 1
        raise InputError(source, place(i), f"t={t[i]:.9g} is not after the previous row's t={t[i - 1]:.9g}")
    if len(dt) and np.median(dt) * limits.max_rate_hz < 1:
        raise InputError(source, None, f"median frame rate {1 / np.median(dt):.4g} Hz is above "
                                       f"{limits.max_rate_hz:g} Hz (resampled? raise the limit with --max-rate-hz)")
    dth = np.diff(poses[:, 2])
    turns = np.round(dth / (2 * math.pi))
    jump = np.abs(dth) > math.pi
    off = np.abs(dth - 2 * math.pi * turns)
    bad = jump & (off > WRAP_TOL_RAD)
    if bad.any():
        i = int(np.argmax(bad)) + 1
        raise InputError(source, place(i), f"theta jumps {dth[i - 1]:+.3f} rad from the previous row: "
                                           "too fast for motion and not a 2 pi wrap")
    wraps = jump & (turns != 0)
    if wraps.any():
        poses[1:, 2] -= 2 * math.pi * np.cumsum(np.where(wraps, turns, 0.0))
    return ObservationLog(t, poses, int(np.abs(turns[wraps]).sum()))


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
    """Write text atomically (apo_contacts.outputs.atomic_write)."""
    atomic_write(path, lambda f: f.write(text), newline="\n")
