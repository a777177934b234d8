"""The modeling pipeline: observations -> contact sets -> segments -> the path model.

    detect pairs (apo_contacts.detect) -> score candidate features (select) ->
    segment (segment) -> transition points (intersect) -> pinned curves on each
    feature (pathfit) -> corrected observations + a densely sampled path.

``build_model`` is the offline entry (``apo model``); ``incremental.IncrementalModeler``
gives the provisional segmentation while a demonstration is still running (the path_modeler
node) and its ``finish`` is exactly ``build_model`` on everything it was given. Contact
states (implied contacts, events, adjacency) are in ``states``, the second looks at a
segmentation in ``resegment``, path clearing in ``pathclear``.
"""

import json
import time
from dataclasses import dataclass, field

import numpy as np

from apo_contacts.collision import COLLISION_TOL, penetration_depth
from apo_contacts.contacts import Contact, format_contact_set
from apo_contacts.detect import detect_pairs
from apo_contacts.features import FeatureTable
from apo_cspace.boundary import drop_transit_runs, refine_boundaries
from apo_cspace.estimator import HMMParams, NoiseModel, alternatives, estimate
from apo_cspace.features import FeatureCache
from apo_cspace.features.base import unwrap_to
from apo_cspace.intersect import transition_point
from apo_cspace.nearest import nearest
from apo_cspace.numeric import config_distance
from apo_cspace.pathclear import (
    clear_path,
    interval_depth,
    interval_depth_many,
    push_out_many,
    unwrap_like,
)
from apo_cspace.pathfit import fit_chain, fit_on_feature, fit_pinned, pooled_noise
from apo_cspace.resegment import connected, relabel, with_neighbour_states
from apo_cspace.segment import SegmentParams, segment
from apo_cspace.select import SelectionParams, score_candidates
from apo_cspace.states import adjacency, named_state, state_steps, with_implied

TRANSITION_REACH = 0.005  # m: a transition point this far from both segments' fits is not believed


@dataclass(frozen=True)
class ModelParams:
    selection: SelectionParams
    segmentation: SegmentParams = SegmentParams()
    window: int = 2
    # A boundary may move by n // boundary_frames frames to its hinge fit (boundary.py; 0 = off):
    # at low frame rates the per-frame choice is already within a frame, at high ones the
    # selection's Occam bias spans several frames.
    boundary_frames: int = 40
    # Interior runs of at most max(1, n // transit_frames) frames are a c-space vertex or edge
    # passed through on the way (a vertex sliding over a corner) or a glitch, not a segment
    # of their own: a path segment needs two observations to be fitted.
    transit_frames: int = 200
    # "select": per-frame costs and the corrective passes; "hmm": estimator.py (evidence over time)
    estimator: str = "select"
    hmm: HMMParams = None

    @staticmethod
    def for_scene(scene, sigma=None, estimator="select"):
        """Defaults from the scene's tolerances (set by users at 2-3 sigma of their tracker's noise)."""
        s = sigma if sigma is not None else scene.tolerances.ve / 2.5
        return ModelParams(selection=SelectionParams(sigma=s), estimator=estimator,
                           hmm=HMMParams(noise=NoiseModel(sigma=s)))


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
    infeasible: dict = None  # set when the segment's path could not be kept out of the parts
    confidence: float = None  # p(the contact set holds over the whole run), estimator "hmm"

    def to_json(self):
        out = {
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
        if self.infeasible:
            out["infeasible"] = dict(self.infeasible)
        if self.confidence is not None:
            out["confidence"] = round(float(self.confidence), 6)
        return out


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
    p_state: np.ndarray = None  # (N,) p(segment's contact set is the true one at the frame)
    alternatives: list = None  # per frame [(contact set, p)], most likely first

    def to_json(self):
        obs = []
        for i in range(len(self.t)):
            entry = {"t": float(self.t[i]), "segment": int(self.labels[i]), "corrected": [float(v) for v in self.corrected[i]]}
            if self.outlier[i]:
                entry["outlier"] = True
            if self.p_state is not None:
                entry["p_state"] = round(float(self.p_state[i]), 6)
                entry["alternatives"] = [{"contacts": [c.to_json() for c in sorted(cs)], "p": round(float(p), 6)}
                                         for cs, p in self.alternatives[i]]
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
                + (f"  INFEASIBLE: {s.infeasible['reason']}" if s.infeasible else "")
            )
        return lines


_SCENES = {}  # scene JSON -> (FeatureTable, FeatureCache): c-space features outlive one log
_SCENES_KEPT = 8


def scene_features(scene):
    """The feature table and the (shared, growing) c-space feature cache of a scene.

    Building a feature (solving for c-space vertices, validity intervals) costs far more
    than projecting onto it, and the same scene is modeled again and again (every
    demonstration, every frame of a live one), so features are kept per scene.
    """
    key = json.dumps(scene.to_json(), sort_keys=True)
    hit = _SCENES.get(key)
    if hit is None:
        if len(_SCENES) >= _SCENES_KEPT:
            _SCENES.pop(next(iter(_SCENES)))
        table = FeatureTable(scene)
        hit = _SCENES[key] = (table, FeatureCache(table))
    return hit


def build_model(scene, t, poses, params=None, progress=None, candidates=None):
    """Model the observed compliant motion; returns a Model (to_json: formats.md model).

    ``candidates`` (select.Candidates of exactly these poses, as IncrementalModeler keeps
    them) skips contact detection and scoring, which are most of the cost.
    """
    t = np.asarray(t, dtype=float)
    given = np.asarray(poses, dtype=float).reshape(-1, 3)
    # one theta branch along the log (formats.md: angles are not wrapped; a log that wraps them
    # would make every later stage follow 2 pi jumps): the model is continuous from the first
    # observation's branch
    poses = given.copy()
    poses[:, 2] = np.unwrap(poses[:, 2])
    params = params or ModelParams.for_scene(scene)
    report = progress or (lambda stage, done, total: None)
    timing = {}
    clock = time.perf_counter()
    table, features = scene_features(scene)
    n = len(t)

    p_state = alts = None
    if params.estimator == "hmm":
        pairs = detect_pairs(table, poses, scene.tolerances)
        timing["detect_s"] = time.perf_counter() - clock
        report("contacts", n, n)
        decision = estimate(table, features, t, poses, pairs, params.hmm, report)
        segments, outlier, p_state, alts = _decided_segments(table, features, decision, t, poses)
        timing["select_s"] = time.perf_counter() - clock - sum(timing.values())
        report("selection", n, n)
    else:
        segments, outlier = _selected_segments(table, features, t, poses, params, candidates, scene, timing, clock, report)
    timing["segment_s"] = time.perf_counter() - clock - sum(timing.values())
    noise = _place_transitions(table, features, segments, t, poses, outlier)
    timing["intersect_s"] = time.perf_counter() - clock - sum(timing.values())
    corrected, path = _fit_segments(table, features, segments, t, poses, outlier, noise)
    timing["fit_s"] = time.perf_counter() - clock - sum(timing.values())
    report("path", n, n)
    labels = np.empty(n, dtype=int)
    for k, s in enumerate(segments):
        labels[s.first : s.last + 1] = k
    d = poses - corrected
    distance = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (table.m_radius * d[:, 2]) ** 2)
    timing["total_s"] = time.perf_counter() - clock
    return Model(scene.name, t, given, corrected, labels, outlier, distance, segments, path, timing, p_state, alts)


def _decided_segments(table, features, decision, t, poses):
    """Segments of the estimator's Viterbi runs, with the probabilities of formats.md."""
    segments = []
    for (sid, a, b), conf in zip(decision.runs, decision.confidence, strict=True):
        seg = Segment(*named_state(table, features, decision.states[sid], poses[a]), a, b, float(t[a]), float(t[b]))
        seg.confidence = conf
        segments.append(seg)
    idx = np.arange(len(t))
    p_state = decision.posterior[idx, decision.labels]
    alts = [alternatives(decision.posterior, i, decision.labels[i], decision.states) for i in idx]
    return segments, decision.outlier, p_state, alts


def _selected_segments(table, features, t, poses, params, candidates, scene, timing, clock, report):
    """Segments of the per-frame selection and its corrective passes (estimator "select")."""
    n = len(t)
    if candidates is None:
        pairs = detect_pairs(table, poses, scene.tolerances)
        timing["detect_s"] = time.perf_counter() - clock
        report("contacts", n, n)
        cands = score_candidates(table, features, poses, pairs, params.selection, params.window)
    else:
        cands = candidates
    timing["select_s"] = time.perf_counter() - clock - sum(timing.values())
    report("selection", n, n)
    steps = state_steps(table, features, cands.states)
    seg = segment(cands, n, params.segmentation, steps)
    seg = with_neighbour_states(seg, cands.states, table, features, poses, params, steps)
    seg, steps = connected(seg, cands.states, table, features, poses, params, steps)
    window = n // params.boundary_frames if params.boundary_frames else 0
    transit = max(1, n // params.transit_frames) if params.transit_frames else 0
    adjacent = adjacency(table, features, cands.states, steps)
    runs = drop_transit_runs(seg.runs, transit, adjacent)
    if window:
        runs = refine_boundaries(table, t, poses, runs, cands.states, window, lambda cs: with_implied(table, cs))
        runs = drop_transit_runs(runs, transit, adjacent)  # a boundary moved onto its neighbour's
    if runs != seg.runs:
        seg = relabel(seg, runs, cands.states, table, features, poses, params.selection, params.segmentation.outlier_cost)
    segments = [
        Segment(*named_state(table, features, cands.states[sid], poses[a]), a, b, float(t[a]), float(t[b]))
        for sid, a, b in seg.runs
    ]
    return segments, seg.outlier


def _place_transitions(table, features, segments, t, poses, outlier):
    """Compute each segment's start/end: the intersection with its neighbours' features.

    Each segment is first fitted alone (a smooth curve on its feature, ends free) to find
    when two neighbours meet (_meeting). The curves of all segments are then fitted again
    as one chain in configuration space, each ending where the next begins (pathfit.fit_chain),
    so a transition is placed by the frames of both of its segments, a short segment next to
    a long one mostly by the long one, instead of by two extrapolations. The chain's joint
    point is finally moved to the nearest configuration on the union feature (intersect).

    Only the demonstration's two ends may be held at rest: at a transition the part moves.
    Returns the observation noise pooled over these fits (pathfit.pooled_noise).
    """
    smooth, terms, idxs, spaces = [], [], [], []
    last = len(segments) - 1
    for k, s in enumerate(segments):
        idx = _inliers(s, outlier)
        curve = fit_on_feature(s.feature, t[idx], poses[idx], t[s.first], t[s.last], rest=_end_rule(k, last))
        smooth.append(curve(t[s.first : s.last + 1])[0])
        terms.append(curve.terms)
        idxs.append(idx)
        spaces.append(curve.space)
    meet = []
    for k in range(len(segments) - 1):
        a, b = segments[k], segments[k + 1]
        meet.append(_meeting(t, smooth[k], a, smooth[k + 1], b, table.m_radius))
    noise = pooled_noise(spaces)
    rest = _end_rests(segments, t, poses, idxs, noise, terms)
    ends = _chain_ends(segments, t, poses, idxs, terms, [m[0] for m in meet], rest)
    for k in range(len(segments) - 1):
        a, b = segments[k], segments[k + 1]
        tau, qa, qb = meet[k]
        q0 = unwrap_like(ends[k + 1], poses[a.last])
        q, info = transition_point(table, a.feature, b.feature, q0[None], q0[None],
                                   t_a=[tau], t_b=[tau], fit="nearest", cache=features, report=False)
        q = unwrap_like(np.asarray(q, dtype=float).reshape(3), poses[a.last])
        mid = 0.5 * (qa + qb)
        if float(config_distance(q[None], mid[None], table.m_radius)[0]) > TRANSITION_REACH:
            # The two features meet nowhere near the data (a mislabelled segment near a
            # degenerate contact): bridge on the next feature instead of following the
            # intersection off to infinity. The path stays continuous and near the data.
            q = unwrap_like(nearest(b.feature, mid[None])[0], poses[a.last])
            info = dict(info, method="bridged", note="features do not meet near the observations")
        a.end, b.start = q, q.copy()
        a.t_end, b.t_start = tau, tau
        a.transition_info = dict(info, t=tau)
    return noise


def _inliers(s, outlier):
    """Indices of a segment's observations that are not outliers (its first one if none is)."""
    return np.array([i for i in range(s.first, s.last + 1) if not outlier[i]] or [s.first])


def _end_rule(k, last):
    """fit_pinned's rest rule for segment k of 0..last: only the demonstration's own two ends
    may be at rest (at a transition the part moves)."""
    return ("auto" if k == 0 else False, "auto" if k == last else False)


def _end_rests(segments, t, poses, idxs, noise, terms):
    """(start (3,), end (3,)) flags: the coordinates in which the demonstration starts and ends at
    rest, as the first and last segments' fits with the pooled noise decide it; ``terms`` of
    those segments are updated to the ones these fits chose (a rest may need one more)."""
    last = len(segments) - 1
    flags = {}
    for k in sorted({0, last}):
        s, idx = segments[k], idxs[k]
        space = fit_pinned(t[idx], poses[idx], t[s.first], t[s.last], rest=_end_rule(k, last), noise=noise)
        flags[k] = space.rest
        terms[k] = space.terms
    return (np.array([r[0] for r in flags[0]]), np.array([r[1] for r in flags[last]]))


def _chain_ends(segments, t, poses, idxs, terms, taus, rest=None):
    """Joint end points (K + 1, 3) of the segments' curves in configuration space (fit_chain;
    ``rest`` its start/end rest flags).

    A vertex segment does not move: both its ends are the vertex.
    """
    poses = poses.copy()
    poses[:, 2] = np.unwrap(poses[:, 2])  # one theta branch along the whole chain
    bounds = [t[segments[0].first], *taus, t[segments[-1].last]]
    fixed, pieces = {}, []
    for k, (s, idx) in enumerate(zip(segments, idxs, strict=True)):
        if s.feature.dimension == 0:
            v = unwrap_like(s.feature.project(poses[idx[:1]])[0], poses[idx[0]])
            fixed[k] = fixed[k + 1] = v
            pieces.append((np.zeros(0), np.zeros((0, 3)), bounds[k], bounds[k + 1], [0, 0, 0]))
        else:
            pieces.append((t[idx], poses[idx], bounds[k], bounds[k + 1], terms[k]))
    return fit_chain(pieces, fixed, rest)


def _meeting(t, qa_s, a, qb_s, b, rho, steps=41):
    """When and where two segments' smooth fits meet: each extended linearly past its end
    frame, the time in between at which the two are closest, and both points then.

    A transition rarely falls midway between two frames; placing it at the meeting time
    keeps the pinned path from being dragged by up to half a frame of motion.
    """
    ta0, ta1 = (t[a.last - 1], t[a.last]) if a.last > a.first else (t[a.last] - 1.0, t[a.last])
    tb0, tb1 = (t[b.first], t[b.first + 1]) if b.last > b.first else (t[b.first], t[b.first] + 1.0)
    va = (qa_s[-1] - qa_s[-2]) / (ta1 - ta0) if a.last > a.first else np.zeros(3)
    vb = (qb_s[1] - qb_s[0]) / (tb1 - tb0) if b.last > b.first else np.zeros(3)
    taus = np.linspace(t[a.last], t[b.first], steps)
    pa = qa_s[-1][None] + va[None] * (taus - t[a.last])[:, None]
    pb = qb_s[0][None] + vb[None] * (taus - t[b.first])[:, None]
    d = pa - pb
    j = int(np.argmin(d[:, 0] ** 2 + d[:, 1] ** 2 + (rho * d[:, 2]) ** 2))
    return float(taus[j]), pa[j], pb[j]


def _fit_segments(table, features, segments, t, poses, outlier, noise=None):
    """Corrected observations and the dense path: a pinned smooth curve on each segment's feature,
    kept out of the fixed parts along every interval between its samples (pathclear).
    ``noise``: the pooled observation noise for the rest test of the free ends (fit_pinned)."""
    curves, denses, obs, paths = [], [], [], []
    for s in segments:
        on_curve, dense = _segment_curve(s, t, poses, outlier, noise)
        raw = on_curve.bare(dense)  # dense holds the observation times: evaluated once
        path_q = on_curve(dense, raw)
        if s.start is not None:
            path_q[0] = s.start
        else:
            s.start = path_q[0].copy()
        if s.end is not None:
            path_q[-1] = s.end
        else:
            s.end = path_q[-1].copy()
        curves.append(on_curve)
        denses.append(dense)
        at_obs = raw[np.searchsorted(dense, t[s.first : s.last + 1])]
        obs.append(unwrap_like(at_obs, poses[s.first : s.last + 1]))
        paths.append(path_q)
    states = [s.state for s in segments]
    pushed, obs_depth = push_out_many(table, features, states + states, obs + paths)
    obs, paths = pushed[: len(segments)], pushed[len(segments) :]
    corrected = np.empty_like(poses)
    path_parts = []
    for k, (s, depth) in enumerate(zip(segments, interval_depth_many(table, paths), strict=True)):
        dense, path_q, depth = clear_path(table, features, s.state, curves[k], denses[k], paths[k], depth)
        corrected[s.first : s.last + 1] = obs[k]
        deepest = max(float(depth.max(initial=0.0)), float(obs_depth[k].max(initial=0.0)))
        if deepest > COLLISION_TOL:
            s.infeasible = {"reason": f"path penetrates a fixed part by {1e3 * deepest:.3f} mm and no "
                                      f"configuration in contact nearby removes it",
                            "penetration_m": deepest}
        rows = np.column_stack([dense, path_q])
        path_parts.append(rows if k == 0 else rows[1:])
    return corrected, np.concatenate(path_parts)


def _segment_curve(s, t, poses, outlier, noise):
    """(on_curve(times) -> (M, 3) on the branch of the observations, dense sample times) of a
    segment's pinned fit; ``on_curve.bare`` is the curve without that unwrapping."""
    idx = _inliers(s, outlier)
    times = np.concatenate([[s.t_start], t[s.first : s.last + 1], [s.t_end]])
    dense = np.unique(np.concatenate([times, 0.5 * (times[:-1] + times[1:])]))
    curve = fit_on_feature(s.feature, t[idx], poses[idx], s.t_start, s.t_end, s.start, s.end, noise=noise)

    def on_curve(tt, raw=None):
        q = (curve(tt)[0] if raw is None else raw).copy()  # raw: curve(tt) when already evaluated
        q[:, 2] = unwrap_to(q[:, 2], np.interp(tt, t[idx], poses[idx, 2]))
        return q

    on_curve.bare = lambda tt: curve(tt)[0]
    return on_curve, dense


def max_penetration(scene, model):
    """Deepest penetration (m) of the model's path (its samples and every interval between
    them, as the executor checks it) and of its corrected observations."""
    table = FeatureTable(scene)
    return float(max(interval_depth(table, model.path[:, 1:]).max(initial=0.0),
                     penetration_depth(table, model.corrected).max()))


def contacts_from_json(items):
    return frozenset(Contact.from_json(d) for d in items)


