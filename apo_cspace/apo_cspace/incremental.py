"""The modeler of a demonstration still running (the path_modeler node): a provisional
segmentation after every observation, and at the end exactly ``build_model``."""

from dataclasses import dataclass

import numpy as np

from apo_contacts.contacts import reduce_contacts
from apo_contacts.detect import detect_pairs
from apo_cspace.estimator import alternatives, estimate
from apo_cspace.features.base import unwrap_to
from apo_cspace.model import ModelParams, build_model, scene_features
from apo_cspace.segment import cost_matrix, viterbi
from apo_cspace.select import FREE, Candidates, candidate_sets, score_set, state_order
from apo_cspace.states import named_state, state_steps


@dataclass
class FrameUpdate:
    """What the incremental modeler knows after one more observation."""

    index: int
    detected: frozenset  # reduced contact set of conditions (1)-(3) at this frame
    state: frozenset  # the provisional selected contact set of this frame
    runs: list  # provisional segments so far: [(contact set, first, last)]
    p_state: float = None  # estimator "hmm": p(state is the true contact set at this frame)
    alternatives: list = None  # estimator "hmm": [(contact set, p)] of this frame, most likely first
    confidence: list = None  # estimator "hmm": per run, p(its contact set holds over the whole run)


class IncrementalModeler:
    """Segmentation while a demonstration runs; ``finish()`` equals ``build_model`` exactly.

    Each new frame is detected; its candidate sets are shared with the ``window`` frames
    before it (as offline), whose candidate lists just grew, and those are rescored. Once
    a frame is ``window`` frames old its costs are final and equal to the offline ones, so
    the provisional Viterbi path converges to the offline one (before the boundary
    refinement, which needs the frames on both sides of a boundary).
    """

    def __init__(self, scene, params=None):
        self.scene = scene
        self.params = params or ModelParams.for_scene(scene)
        self.table, self.features = scene_features(scene)
        self.t, self.poses, self.detected, self.frame_sets = [], [], [], []
        self.states = [FREE]
        self.costs = {}  # frame -> {state id: cost}

    def add(self, t, pose):
        if self.t and not t > self.t[-1]:
            raise ValueError(f"observation time {t} is not after {self.t[-1]}")
        pose = np.asarray(pose, dtype=float).reshape(3)
        if not np.all(np.isfinite(pose)):
            raise ValueError("observation pose is not finite")
        if self.params.estimator == "hmm":
            return self._add_hmm(float(t), pose)
        i = len(self.t)
        self.t.append(float(t))
        self.poses.append(pose)
        pairs = detect_pairs(self.table, pose[None], self.scene.tolerances)[0]
        self.detected.append(reduce_contacts(pairs, self.table))
        w = self.params.window
        sets = candidate_sets(pairs, self.table, self.params.selection.max_contacts, self.features.reduce_memo)
        self.frame_sets.append({FREE})
        for j in range(max(0, i - w), i):
            self.frame_sets[i] |= self._own_sets[j]
        self._own_sets = getattr(self, "_own_sets", []) + [sets]
        for j in range(max(0, i - w), i + 1):
            self.frame_sets[j] |= sets
        qq = np.asarray(self.poses)
        for j in range(max(0, i - w), i + 1):
            row = self.costs.setdefault(j, {})
            for cs in self.frame_sets[j]:
                keep, cost, _ = score_set(self.table, self.features, cs, qq[j][None], self.params.selection)
                if cs not in self.states and keep[0]:
                    self.states.append(cs)
                if cs in self.states:
                    sid = self.states.index(cs)
                    if keep[0]:
                        row[sid] = float(cost[0])
                    else:
                        row.pop(sid, None)
        cands = self._candidates()
        steps = state_steps(self.table, self.features, cands.states)
        labels = viterbi(cost_matrix(cands, i + 1), self.params.segmentation, steps)
        runs, start = [], 0
        for k in range(1, i + 2):
            if k == i + 1 or labels[k] != labels[start]:
                state = named_state(self.table, self.features, cands.states[labels[start]], qq[start])[0]
                runs.append((state, start, k - 1))
                start = k
        return FrameUpdate(i, self.detected[i], runs[-1][0], runs)

    HORIZON = 32  # frames the provisional estimate of estimator "hmm" looks at

    def _add_hmm(self, t, pose):
        """The estimator on the latest HORIZON frames (bounded work per frame); older frames keep
        the contact set they had when they left it. finish() decides all frames at once."""
        if self.poses:
            pose = pose.copy()
            pose[2] = float(unwrap_to(np.array([pose[2]]), np.array([self.poses[-1][2]]))[0])
        i = len(self.t)
        self.t.append(t)
        self.poses.append(pose)
        pairs = detect_pairs(self.table, pose[None], self.scene.tolerances)[0]
        self.pairs = getattr(self, "pairs", []) + [pairs]
        self.detected.append(reduce_contacts(pairs, self.table))
        lo = max(0, i + 1 - self.HORIZON)
        qq = np.asarray(self.poses[lo:])
        d = estimate(self.table, self.features, np.asarray(self.t[lo:]), qq, self.pairs[lo:], self.params.hmm)
        named = {}
        sets = getattr(self, "frame_state", [])[:lo]
        for sid, a, b in d.runs:
            if sid not in named:
                named[sid] = named_state(self.table, self.features, d.states[sid], qq[a])[0]
            sets += [named[sid]] * (b - a + 1)
        self.frame_state = sets
        runs, conf, start = [], [], 0
        local = {(lo + a): c for (_, a, _), c in zip(d.runs, d.confidence, strict=True)}
        for k in range(1, i + 2):
            if k == i + 1 or sets[k] != sets[start]:
                runs.append((sets[start], start, k - 1))
                conf.append(local.get(max(start, lo)) if k - 1 >= lo else None)
                start = k
        label = int(d.labels[-1])
        return FrameUpdate(i, self.detected[i], sets[-1], runs, float(d.posterior[-1, label]),
                           alternatives(d.posterior, len(qq) - 1, label, d.states), conf)

    def _candidates(self):
        """The scores so far as select.Candidates, states in the offline order (same ids, same ties)."""
        used = {sid for row in self.costs.values() for sid in row}  # as offline: only states scored somewhere
        order = sorted(used, key=lambda k: state_order(self.states[k]))
        new_id = {old: new for new, old in enumerate(order)}
        entries = [(f, new_id[sid], c) for f, row in self.costs.items() for sid, c in row.items()]
        fi, st, co = (np.array(v) for v in zip(*entries, strict=True))
        return Candidates([self.states[k] for k in order], st.astype(int), fi.astype(int), co, None)

    def finish(self):
        """The full model of everything added so far: equal to build_model on the same poses,
        from the scores already computed frame by frame."""
        if not self.t:
            raise ValueError("no observations")
        if self.params.estimator == "hmm":
            return build_model(self.scene, np.asarray(self.t), np.asarray(self.poses), self.params)
        return build_model(self.scene, np.asarray(self.t), np.asarray(self.poses), self.params,
                           candidates=self._candidates())
