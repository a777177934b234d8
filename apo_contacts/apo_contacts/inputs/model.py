"""The model JSON of formats.md, checked once for every reader (``apo execute``, ``apo plot``,
the executor node): types, finite numbers, indices, feature names, the scene it models, and
the optional ``coverage`` of a model of part of a demonstration.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from apo_contacts.contacts import KINDS, Contact
from apo_contacts.errors import InputError
from apo_contacts.inputs import values as v
from apo_contacts.inputs.files import read_json

MAX_PATH_SAMPLES = 2_000_000  # 64 MB of samples; a longer path is not a model of ours


@dataclass(frozen=True)
class ModelSegment:
    """One checked segment: contact set, dimension, feature name, time span, end configurations.

    ``t0``/``t1`` are the times of its first and last observation (inf when it has none);
    ``span`` is (``t_start``, ``t_end``) when the model gives them, else (t0, t1).
    """

    contacts: frozenset
    dimension: int
    feature: str
    t0: float
    t1: float
    start: np.ndarray = field(repr=False)
    end: np.ndarray = field(repr=False)
    observations: tuple = None  # (first, last) index, when given
    span: tuple = None


@dataclass(frozen=True)
class CheckedModel:
    """A model whose every field a reader uses has been checked (arrays, not JSON)."""

    source: str
    scene: str
    samples: np.ndarray  # (n, 4) t, x, y, theta
    obs_t: np.ndarray  # (m,)
    obs_segment: np.ndarray  # (m,) int
    corrected: np.ndarray  # (m, 3), NaN rows where an observation has no "corrected"
    segments: tuple
    coverage: dict = None  # {"observations": n, "expected": m} of a model of part of a demonstration

    @property
    def partial(self):
        """True when the model says it covers fewer observations than the demonstration had."""
        return self.coverage is not None and self.coverage["observations"] < self.coverage["expected"]

    def plot_json(self):
        """The model as plain JSON of checked values only (what the pictures draw)."""
        return {
            "scene": self.scene,
            "path": self.samples.tolist(),
            "observations": [{"t": float(t), "segment": int(s), "corrected": c.tolist()}
                             for t, s, c in zip(self.obs_t, self.obs_segment, self.corrected, strict=True)],
            "segments": [{"contacts": [c.to_json() for c in sorted(s.contacts)], "dimension": s.dimension,
                          "feature": s.feature, "t_start": s.span[0], "t_end": s.span[1],
                          "start": s.start.tolist(), "end": s.end.tolist()} for s in self.segments],
        }


def load_model_json(path, table=None, scene_name=None, complete=False):
    """Read and check a model JSON file (see check_model)."""
    return check_model(read_json(path, "model file"), str(path), table, scene_name, complete)


def check_model(data, source="<model>", table=None, scene_name=None, complete=False):
    """CheckedModel of parsed model JSON; InputError naming the field otherwise.

    ``table`` (FeatureTable) checks contact feature names against the scene; ``scene_name``
    refuses a model of another scene; ``complete`` requires observations (all with
    ``corrected``) and segments, as the pictures do.
    """
    v.mapping(data, source, None, "a JSON object (the model)")
    name = data.get("scene")
    if name is not None:
        v.string(name, source, "scene")
        if scene_name is not None and name != scene_name:
            raise InputError(source, "scene", f"model of scene {name!r}, not of {scene_name!r}")
    samples = _rows(data.get("path"), source, "path", 4, MAX_PATH_SAMPLES)
    if len(samples) < 2:
        raise InputError(source, "path", "needs at least 2 samples")
    bad = np.flatnonzero(np.diff(samples[:, 0]) < 0)
    if len(bad):
        raise InputError(source, f"path[{bad[0] + 1}][0]", "t decreases (must be non-decreasing)")
    segs_data = v.sequence(data.get("segments", []), source, "segments", 1 if complete else 0)
    obs_data = v.sequence(data.get("observations", []), source, "observations", 1 if complete else 0)
    for k, s in enumerate(segs_data):  # each an object before observations index them
        v.mapping(s, source, f"segments[{k}]")
    obs_t, obs_seg, corrected = _observations(obs_data, source, len(segs_data), complete)
    segments = tuple(_segment(s, source, f"segments[{k}]", table, obs_t, obs_seg, k)
                     for k, s in enumerate(segs_data))
    coverage = _coverage(data.get("coverage"), source, len(obs_t))
    return CheckedModel(source, name, samples, obs_t, obs_seg, corrected, segments, coverage)


def _rows(rows, source, where, width, max_rows):
    v.sequence(rows, source, where, what=f"a list of [{width} numbers]")
    if len(rows) > max_rows:
        raise InputError(source, where, f"{len(rows)} rows, more than {max_rows}")
    for i, r in enumerate(rows):
        if not (isinstance(r, list) and len(r) == width):
            raise InputError(source, f"{where}[{i}]", f"must be a list of {width} numbers")
        for j, x in enumerate(r):
            if not v.is_number(x):
                raise InputError(source, f"{where}[{i}][{j}]", "must be a finite number (NaN/inf/missing)")
            if abs(x) > (v.MAX_COORD_M if width == 3 or j > 0 else 1e12):
                raise InputError(source, f"{where}[{i}][{j}]", f"{x:.3g} is out of range")
    return np.array(rows, dtype=float).reshape(-1, width)


def _config(x, source, where):
    return _rows([x] if isinstance(x, list) else x, source, where, 3, 1)[0]


def _observations(obs, source, n_segments, complete):
    t, seg, corr = np.empty(len(obs)), np.empty(len(obs), dtype=int), np.full((len(obs), 3), np.nan)
    for i, o in enumerate(obs):
        w = f"observations[{i}]"
        v.mapping(o, source, w)
        t[i] = v.number(o.get("t"), source, f"{w}.t", -1e12, 1e12)
        if i and t[i] < t[i - 1]:
            raise InputError(source, f"{w}.t", "observation times must not decrease")
        s = o.get("segment")
        if not isinstance(s, int) or isinstance(s, bool) or not 0 <= s < n_segments:
            raise InputError(source, f"{w}.segment", f"must be an index into segments (0..{n_segments - 1})")
        seg[i] = s
        if "corrected" in o:
            corr[i] = _config(o["corrected"], source, f"{w}.corrected")
        elif complete:
            raise InputError(source, f"{w}.corrected", "missing")
    return t, seg, corr


def _segment(s, source, w, table, obs_t, obs_seg, k):
    v.mapping(s, source, w)
    contacts = v.sequence(s.get("contacts", []), source, f"{w}.contacts")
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
                except (KeyError, ValueError, IndexError):
                    raise InputError(source, f"{cw}.{key}", f"unknown feature {name[:40]!r} in this scene") from None
        cs.append(Contact(c["kind"], c["moving"], c["fixed"]))
    dim = v.integer(s.get("dimension", 3 if not cs else 2), source, f"{w}.dimension", 0, 3)
    feature = s.get("feature", "")
    v.string(feature, source, f"{w}.feature", empty=True)
    start = _config(s.get("start"), source, f"{w}.start")
    end = _config(s.get("end"), source, f"{w}.end")
    rng = s.get("observations")
    if rng is not None:
        v.sequence(rng, source, f"{w}.observations", 2, "a list [first, last]")
        last = max(len(obs_t) - 1, 0)
        rng = tuple(v.integer(x, source, f"{w}.observations[{j}]", 0, last) for j, x in enumerate(rng[:2]))
        if rng[1] < rng[0]:
            raise InputError(source, f"{w}.observations", "last index before the first")
    mine = obs_t[obs_seg == k]
    t0, t1 = (float(mine.min()), float(mine.max())) if len(mine) else (math.inf, math.inf)
    if len(mine) == 0 and rng is not None and len(obs_t):
        t0, t1 = float(obs_t[rng[0]]), float(obs_t[rng[1]])
    span = (t0, t1)
    if "t_start" in s or "t_end" in s:
        a = v.number(s.get("t_start"), source, f"{w}.t_start", -1e12, 1e12)
        span = (a, v.number(s.get("t_end"), source, f"{w}.t_end", a, 1e12))
    return ModelSegment(frozenset(cs), dim, feature, t0, t1, start, end, rng, span)


def _coverage(c, source, n_obs):
    """The optional ``coverage``: {"observations": n covered, "expected": m announced or seen}."""
    if c is None:
        return None
    v.mapping(c, source, "coverage")
    n = v.integer(c.get("observations"), source, "coverage.observations", 0)
    m = v.integer(c.get("expected"), source, "coverage.expected", n)
    if n != n_obs:
        raise InputError(source, "coverage.observations", f"says {n}, but the model lists {n_obs} observations")
    return {"observations": n, "expected": m}
