"""Reading the model JSON of formats.md into what the executor runs (strict, one-line errors)."""

import math
from dataclasses import dataclass, field

import numpy as np

from apo_contacts.contacts import KINDS, Contact
from apo_contacts.errors import InputError, read_json


@dataclass(frozen=True)
class Segment:
    """One model segment: reduced contact set, c-space dimension, time span, end configurations."""

    contacts: frozenset
    dimension: int
    feature: str
    t0: float
    t1: float
    start: np.ndarray = field(repr=False)
    end: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class ExecPath:
    """A path to execute: samples (n, 4) rows (t, x, y, theta), segment of each row, segments."""

    samples: np.ndarray
    segment_of: np.ndarray
    segments: tuple
    source: str = "<path>"

    @property
    def q(self):
        return self.samples[:, 1:4]

    @property
    def goal(self):
        return self.samples[-1, 1:4].copy()


def load_model(path, table=None):
    """Read a model JSON file; ``table`` (FeatureTable) checks contact feature names."""
    return model_from_json(read_json(path, "model file"), str(path), table)


def model_from_json(data, source="<model>", table=None):
    """ExecPath from a parsed model (formats.md); raises InputError naming the field."""
    if not isinstance(data, dict):
        raise InputError(source, None, "model must be a JSON object")
    samples = _rows(data.get("path"), source, "path", 4)
    if len(samples) < 2:
        raise InputError(source, "path", "needs at least 2 samples")
    bad = np.flatnonzero(np.diff(samples[:, 0]) < 0)
    if len(bad):
        raise InputError(source, f"path[{bad[0] + 1}][0]", "t decreases (must be non-decreasing)")
    segs_data = data.get("segments", [])
    if not isinstance(segs_data, list):
        raise InputError(source, "segments", "must be a list")
    obs_t, obs_seg = _observations(data.get("observations", []), source, len(segs_data))
    segments = []
    for k, s in enumerate(segs_data):
        segments.append(_segment(s, source, f"segments[{k}]", table, obs_t, obs_seg, k))
    segment_of = segment_index(samples[:, 0], segments)
    return ExecPath(samples, segment_of, tuple(segments), source)


def path_from_poses(t, poses, source="<poses>"):
    """ExecPath of bare timed poses (no segments): raw or smoothed observations."""
    samples = np.column_stack([np.asarray(t, float), np.asarray(poses, float)])
    if not np.all(np.isfinite(samples)):
        raise InputError(source, "poses", "contains NaN or infinite values")
    return ExecPath(samples, np.full(len(samples), -1), (), source)


def segment_index(t, segments):
    """Index of the segment each time falls in (-1 before the first / without segments)."""
    if not segments:
        return np.full(len(t), -1)
    starts = np.array([s.t0 for s in segments])
    return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segments) - 1)


def _finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _rows(rows, source, where, width):
    if not isinstance(rows, list):
        raise InputError(source, where, "missing or not a list")
    for i, r in enumerate(rows):
        if not (isinstance(r, list) and len(r) == width):
            raise InputError(source, f"{where}[{i}]", f"must be a list of {width} numbers")
        for j, v in enumerate(r):
            if not _finite(v):
                raise InputError(source, f"{where}[{i}][{j}]", "must be a finite number (NaN/inf/missing)")
    return np.array(rows, dtype=float).reshape(-1, width)


def _config(v, source, where):
    return _rows([v] if isinstance(v, list) else v, source, where, 3)[0]


def _observations(obs, source, n_segments):
    if not isinstance(obs, list):
        raise InputError(source, "observations", "must be a list")
    t, seg = [], []
    for i, o in enumerate(obs):
        w = f"observations[{i}]"
        if not isinstance(o, dict) or not _finite(o.get("t")):
            raise InputError(source, f"{w}.t", "must be a finite number")
        s = o.get("segment")
        if not isinstance(s, int) or isinstance(s, bool) or not 0 <= s < n_segments:
            raise InputError(source, f"{w}.segment", f"must be an index into segments (0..{n_segments - 1})")
        if "corrected" in o:
            _config(o["corrected"], source, f"{w}.corrected")
        t.append(float(o["t"]))
        seg.append(s)
    return np.array(t), np.array(seg, dtype=int)


def _segment(s, source, w, table, obs_t, obs_seg, k):
    if not isinstance(s, dict):
        raise InputError(source, w, "must be an object")
    contacts = s.get("contacts", [])
    if not isinstance(contacts, list):
        raise InputError(source, f"{w}.contacts", "must be a list")
    cs = []
    for i, c in enumerate(contacts):
        cw = f"{w}.contacts[{i}]"
        if not isinstance(c, dict) or c.get("kind") not in KINDS:
            raise InputError(source, f"{cw}.kind", f"must be one of {', '.join(KINDS)}")
        for key in ("moving", "fixed"):
            name = c.get(key)
            if not isinstance(name, str):
                raise InputError(source, f"{cw}.{key}", "must be a feature name")
            if table is not None:
                try:
                    table.index(name)
                except KeyError:
                    raise InputError(source, f"{cw}.{key}", f"unknown feature {name!r} in this scene") from None
        cs.append(Contact(c["kind"], c["moving"], c["fixed"]))
    dim = s.get("dimension", 3 if not cs else 2)
    if not isinstance(dim, int) or not 0 <= dim <= 3:
        raise InputError(source, f"{w}.dimension", "must be 0, 1, 2 or 3")
    start = _config(s.get("start"), source, f"{w}.start")
    end = _config(s.get("end"), source, f"{w}.end")
    mine = obs_t[obs_seg == k]
    t0, t1 = (float(mine.min()), float(mine.max())) if len(mine) else (math.inf, math.inf)
    rng = s.get("observations")
    if len(mine) == 0 and isinstance(rng, list) and len(rng) == 2 and len(obs_t):
        i0, i1 = (min(max(int(v), 0), len(obs_t) - 1) for v in rng)
        t0, t1 = float(obs_t[i0]), float(obs_t[i1])
    return Segment(frozenset(cs), dim, str(s.get("feature", "")), t0, t1, start, end)
