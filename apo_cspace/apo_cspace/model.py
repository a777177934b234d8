"""The modeling pipeline: observations -> contact sets -> segments -> the path model.

    detect pairs (apo_contacts.detect) -> score candidate features (select) ->
    segment (segment) -> transition points (intersect) -> pinned curves on each
    feature (pathfit) -> corrected observations + a densely sampled path.

``build_model`` is the offline entry (``apo model``); ``IncrementalModeler`` gives the
provisional segmentation while a demonstration is still running (the path_modeler node)
and its ``finish`` is exactly ``build_model`` on everything it was given.
"""

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from apo_contacts.collision import penetration_depth
from apo_contacts.contacts import Contact, format_contact_set
from apo_contacts.detect import detect_pairs
from apo_contacts.features import FeatureTable
from apo_cspace.features import FeatureCache
from apo_cspace.intersect import transition_point
from apo_cspace.pathfit import fit_on_feature
from apo_cspace.segment import SegmentParams, segment
from apo_cspace.select import FREE, SelectionParams, score_candidates
from apo_cspace.smooth import VARIANCE_FACTOR, local_quadratic

NEIGHBOURS = 4  # observations of each segment used to place a transition point
PATH_SAMPLES_PER_INTERVAL = 2


@dataclass(frozen=True)
class ModelParams:
    selection: SelectionParams
    segmentation: SegmentParams = SegmentParams()
    smooth: float = 1e-3
    window: int = 2
    smooth_half: int = 3  # selection runs on locally smoothed observations (smooth.py); 0 = raw

    @staticmethod
    def for_scene(scene, sigma=None):
        """Defaults from the scene's tolerances (set by users at 2-3 sigma of their tracker's noise)."""
        s = sigma if sigma is not None else scene.tolerances.ve / 2.5
        return ModelParams(selection=SelectionParams(sigma=s))


@dataclass
class Segment:
    state: frozenset
    feature: object
    first: int
    last: int
    t_start: float
    t_end: float
    start: np.ndarray = None
    end: np.ndarray = None
    transition_info: dict = field(default_factory=dict)

    def to_json(self):
        return {
            "contacts": [c.to_json() for c in sorted(self.state)],
            "dimension": int(self.feature.dimension),
            "feature": self.feature.kind,
            "observations": [self.first, self.last],
            "start": [float(v) for v in self.start],
            "end": [float(v) for v in self.end],
            "t_start": float(self.t_start),
            "t_end": float(self.t_end),
            "params": list(self.feature.param_names),
        }


@dataclass
class Model:
    scene_name: str
    t: np.ndarray
    observed: np.ndarray
    corrected: np.ndarray
    labels: np.ndarray  # segment index per observation
    outlier: np.ndarray
    distance: np.ndarray  # distance of each observation to its corrected pose (m)
    segments: list
    path: np.ndarray  # (M, 4) t, x, y, theta
    timing: dict

    def to_json(self):
        obs = []
        for i in range(len(self.t)):
            entry = {"t": float(self.t[i]), "segment": int(self.labels[i]), "corrected": [float(v) for v in self.corrected[i]]}
            if self.outlier[i]:
                entry["outlier"] = True
            obs.append(entry)
        return {
            "scene": self.scene_name,
            "observations": obs,
            "segments": [s.to_json() for s in self.segments],
            "path": [[float(v) for v in row] for row in self.path],
        }

    def summary_lines(self):
        lines = []
        for k, s in enumerate(self.segments):
            n = s.last - s.first + 1
            lines.append(
                f"  s{k}: {s.feature.kind:<14} dim {s.feature.dimension}  obs {s.first:>4}-{s.last:<4} "
                f"({n:>3})  {s.t_end - s.t_start:6.3f} s  {format_contact_set(s.state)}"
            )
        return lines


def build_model(scene, t, poses, params=None, progress=None):
    """Model the observed compliant motion; returns a Model (to_json: formats.md model)."""
    t = np.asarray(t, dtype=float)
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    params = params or ModelParams.for_scene(scene)
    report = progress or (lambda stage, done, total: None)
    timing = {}
    clock = time.perf_counter()
    table = FeatureTable(scene)
    features = FeatureCache(table)
    n = len(t)

    pairs = detect_pairs(table, poses, scene.tolerances)
    timing["detect_s"] = time.perf_counter() - clock
    report("contacts", n, n)
    if params.smooth_half:
        sel_poses = local_quadratic(t, poses, params.smooth_half)
        sel_params = dataclasses.replace(params.selection, sigma=params.selection.sigma * math.sqrt(VARIANCE_FACTOR[params.smooth_half]))
    else:
        sel_poses, sel_params = poses, params.selection
    cands = score_candidates(table, features, sel_poses, pairs, sel_params, params.window)
    timing["select_s"] = time.perf_counter() - clock - sum(timing.values())
    report("selection", n, n)
    seg = segment(cands, n, params.segmentation)
    segments = [
        Segment(cands.states[sid], features.get(cands.states[sid]), a, b, float(t[a]), float(t[b]))
        for sid, a, b in seg.runs
    ]
    timing["segment_s"] = time.perf_counter() - clock - sum(timing.values())
    _place_transitions(table, segments, t, poses, seg.outlier)
    timing["intersect_s"] = time.perf_counter() - clock - sum(timing.values())
    corrected, path = _fit_segments(table, segments, t, poses, seg.outlier, params)
    timing["fit_s"] = time.perf_counter() - clock - sum(timing.values())
    report("path", n, n)
    labels = np.empty(n, dtype=int)
    for k, s in enumerate(segments):
        labels[s.first : s.last + 1] = k
    d = poses - corrected
    distance = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (table.m_radius * d[:, 2]) ** 2)
    timing["total_s"] = time.perf_counter() - clock
    return Model(scene.name, t, poses, corrected, labels, seg.outlier, distance, segments, path, timing)


def _place_transitions(table, segments, t, poses, outlier):
    """Compute each segment's start/end: the intersection with its neighbours' features."""
    for k in range(len(segments) - 1):
        a, b = segments[k], segments[k + 1]
        ia = [i for i in range(a.first, a.last + 1) if not outlier[i]][-NEIGHBOURS:] or [a.last]
        ib = [i for i in range(b.first, b.last + 1) if not outlier[i]][:NEIGHBOURS] or [b.first]
        q, info = transition_point(table, a.feature, b.feature, poses[ia], poses[ib])
        q = _unwrap_like(np.asarray(q, dtype=float).reshape(3), poses[a.last])
        tau = 0.5 * (t[a.last] + t[b.first])
        a.end, b.start = q, q.copy()
        a.t_end, b.t_start = tau, tau
        a.transition_info = info


def _unwrap_like(q, ref):
    q = q.copy()
    q[..., 2] += 2 * np.pi * np.round((ref[..., 2] - q[..., 2]) / (2 * np.pi))
    return q


def _fit_segments(table, segments, t, poses, outlier, params):
    """Corrected observations and the dense path: a pinned smooth curve on each segment's feature."""
    corrected = np.empty_like(poses)
    path_parts = []
    for k, s in enumerate(segments):
        idx = np.array([i for i in range(s.first, s.last + 1) if not outlier[i]] or [s.first])
        times = np.concatenate([[s.t_start], t[s.first : s.last + 1], [s.t_end]])
        dense = np.unique(np.concatenate([times, 0.5 * (times[:-1] + times[1:])]))
        curve = fit_on_feature(s.feature, t[idx], poses[idx], s.t_start, s.t_end, s.start, s.end, smooth=params.smooth)
        obs_q = _unwrap_like(curve(t[s.first : s.last + 1])[0], poses[s.first : s.last + 1])
        ref = np.interp(dense, t[idx], poses[idx, 2])
        path_q = _unwrap_like(curve(dense)[0], np.stack([ref, ref, ref], axis=1))
        if s.start is not None:
            path_q[0] = s.start
        else:
            s.start = path_q[0].copy()
        if s.end is not None:
            path_q[-1] = s.end
        else:
            s.end = path_q[-1].copy()
        corrected[s.first : s.last + 1] = obs_q
        rows = np.column_stack([dense, path_q])
        path_parts.append(rows if k == 0 else rows[1:])
    return corrected, np.concatenate(path_parts)


def max_penetration(scene, model):
    """Deepest penetration (m) of the model's path samples and corrected observations."""
    table = FeatureTable(scene)
    return float(max(penetration_depth(table, model.path[:, 1:]).max(), penetration_depth(table, model.corrected).max()))


def contacts_from_json(items):
    return frozenset(Contact.from_json(d) for d in items)


@dataclass
class FrameUpdate:
    """What the incremental modeler knows after one more observation."""

    index: int
    detected: frozenset  # reduced contact set of conditions (1)-(3) at this frame
    state: frozenset  # the provisional selected contact set of this frame
    runs: list  # provisional segments so far: [(contact set, first, last)]


class IncrementalModeler:
    """Segmentation while a demonstration runs; ``finish()`` equals ``build_model`` exactly.

    Each new frame is detected; its candidate sets are shared with the ``window`` frames
    before it (as offline), and the last frames, whose smoothed poses and candidate lists
    just changed, are rescored. Once a frame is ``max(window, smooth_half)`` frames old its
    costs are final and equal to the offline ones, so the provisional Viterbi path over
    the frames so far converges to the offline segmentation.
    """

    def __init__(self, scene, params=None):
        self.scene = scene
        self.params = params or ModelParams.for_scene(scene)
        self.table = FeatureTable(scene)
        self.features = FeatureCache(self.table)
        self.t, self.poses, self.detected, self.frame_sets = [], [], [], []
        self.states = [FREE]
        self.costs = {}  # frame -> {state id: cost}

    def add(self, t, pose):
        from apo_contacts.contacts import reduce_contacts
        from apo_cspace.segment import cost_matrix, viterbi
        from apo_cspace.select import Candidates, candidate_sets, score_set

        if self.t and not t > self.t[-1]:
            raise ValueError(f"observation time {t} is not after {self.t[-1]}")
        pose = np.asarray(pose, dtype=float).reshape(3)
        if not np.all(np.isfinite(pose)):
            raise ValueError("observation pose is not finite")
        i = len(self.t)
        self.t.append(float(t))
        self.poses.append(pose)
        pairs = detect_pairs(self.table, pose[None], self.scene.tolerances)[0]
        self.detected.append(reduce_contacts(pairs, self.table))
        w, half = self.params.window, self.params.smooth_half
        sets = candidate_sets(pairs, self.table, self.params.selection.max_contacts)
        self.frame_sets.append({FREE})
        for j in range(max(0, i - w), i):
            self.frame_sets[i] |= self._own_sets[j]
        self._own_sets = getattr(self, "_own_sets", []) + [sets]
        for j in range(max(0, i - w), i + 1):
            self.frame_sets[j] |= sets
        tt, qq = np.asarray(self.t), np.asarray(self.poses)
        sel_params = self.params.selection
        if half:
            lo = max(0, i - 2 * half)
            sel = local_quadratic(tt[lo:], qq[lo:], half)
            sel_params = dataclasses.replace(sel_params, sigma=sel_params.sigma * math.sqrt(VARIANCE_FACTOR[half]))
        else:
            lo, sel = 0, qq
        for j in range(max(0, i - max(w, half)), i + 1):
            row = self.costs.setdefault(j, {})
            for cs in self.frame_sets[j]:
                keep, cost, _ = score_set(self.table, self.features, cs, sel[j - lo][None], sel_params)
                if cs not in self.states and keep[0]:
                    self.states.append(cs)
                if cs in self.states:
                    sid = self.states.index(cs)
                    if keep[0]:
                        row[sid] = float(cost[0])
                    else:
                        row.pop(sid, None)
        entries = [(f, sid, c) for f, row in self.costs.items() for sid, c in row.items()]
        fi, st, co = (np.array(v) for v in zip(*entries, strict=True))
        cands = Candidates(self.states, st.astype(int), fi.astype(int), co, None)
        labels = viterbi(cost_matrix(cands, i + 1), self.params.segmentation)
        runs, start = [], 0
        for k in range(1, i + 2):
            if k == i + 1 or labels[k] != labels[start]:
                runs.append((self.states[labels[start]], start, k - 1))
                start = k
        return FrameUpdate(i, self.detected[i], self.states[labels[i]], runs)

    def finish(self):
        """The full model of everything added so far (identical to build_model)."""
        if not self.t:
            raise ValueError("no observations")
        return build_model(self.scene, np.asarray(self.t), np.asarray(self.poses), self.params)
