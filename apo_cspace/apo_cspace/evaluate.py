"""Scores of a model against a generated demonstration's ground truth (used by bench and tests)."""

from dataclasses import dataclass

import numpy as np

from apo_contacts.features import FeatureTable


@dataclass
class Score:
    frames: int
    contact_accuracy: float  # fraction right among frames > 1 away from a true transition
    sequence_ok: bool  # segment contact-set sequence equals the true one
    true_sequence: list
    model_sequence: list
    rms_raw_mm: float  # position error of raw observations (RMS over vertices' positions)
    rms_corrected_mm: float
    rms_theta_raw_deg: float
    rms_theta_corrected_deg: float
    max_penetration_m: float


def _collapse(sets):
    out = []
    for s in sets:
        if not out or out[-1] != s:
            out.append(s)
    return out


def score_model(scene, demo, model):
    """Compare a Model with a synth Demo (true poses and contact sets per frame)."""
    from apo_contacts.collision import penetration_depth

    truth = list(demo.true_contacts)
    est = [model.segments[k].state for k in model.labels]
    n = len(truth)
    change = np.array([i for i in range(1, n) if truth[i] != truth[i - 1]])
    idx = np.arange(n)
    far = np.ones(n, dtype=bool)
    for c in change:  # the transition lies between frames c-1 and c
        far &= (idx < c - 2) | (idx > c + 1)
    right = np.array([truth[i] == est[i] for i in range(n)])
    acc = float(right[far].mean()) if far.any() else float(right.mean())
    true_seq = _collapse(truth)
    model_seq = [s.state for s in model.segments]
    table = FeatureTable(scene)
    pen = float(max(penetration_depth(table, model.path[:, 1:]).max(), penetration_depth(table, model.corrected).max()))

    def rms_pos(q):
        d = q[:, :2] - demo.true_poses[:, :2]
        return float(np.sqrt(np.mean(np.sum(d**2, axis=1))) * 1e3)

    def rms_th(q):
        return float(np.degrees(np.sqrt(np.mean((q[:, 2] - demo.true_poses[:, 2]) ** 2))))

    return Score(
        n, acc, true_seq == model_seq, true_seq, model_seq,
        rms_pos(demo.observed), rms_pos(model.corrected), rms_th(demo.observed), rms_th(model.corrected), pen,
    )
