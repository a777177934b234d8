"""Scores of a model against a generated demonstration's ground truth (used by bench and tests).

Works for both generators (``synth.generate`` scripted, ``synth.physical`` simulated). The
figures users meet (issue 10):

- ``clear_accuracy``: contact set right on the frames clear of transitions: the true pose
  more than one position sigma (metric dx^2 + dy^2 + (rho dtheta)^2) from the
  configurations where its true contact state begins and ends, and not next to a change (the
  first or last frame of a true run);
- ``false_contacts`` / ``free_frames``: truly free frames clear of transitions labelled in
  contact;
- ``runs3_ok``: the sequence of runs of 3 frames or more (runs shorter than 3 frames dropped,
  equal neighbours merged) is the same for the model's labels and the truth;
- ``pos_ratio`` / ``theta_ratio``: corrected RMS error over raw RMS error;
- ``p_state`` / ``right``: the model's probability that each frame's contact set is right
  (formats.md ``observations[i].p_state``; None when the model gives none) and whether it is,
  for ``calibration``.
"""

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
    clear_accuracy: float = float("nan")  # right among frames clear of transitions (nan: none)
    clear_frames: int = 0
    free_frames: int = 0  # truly free frames clear of transitions
    false_contacts: int = 0  # of those, labelled in contact
    runs3_ok: bool = False
    pos_ratio: float = float("nan")
    theta_ratio: float = float("nan")
    p_state: np.ndarray = None  # (N,) or None
    right: np.ndarray = None  # (N,) bool: the model's set is the true set


def _collapse(sets):
    out = []
    for s in sets:
        if not out or out[-1] != s:
            out.append(s)
    return out


def long_runs(sets, min_len=3):
    """The sequence of runs of ``min_len`` frames or more: shorter runs dropped, equal
    neighbours then merged."""
    runs, i = [], 0
    while i < len(sets):
        j = i
        while j + 1 < len(sets) and sets[j + 1] == sets[i]:
            j += 1
        if j - i + 1 >= min_len:
            runs.append(sets[i])
        i = j + 1
    return _collapse(runs)


def transition_distances(demo, rho):
    """Distance (N,) of each true pose to the configurations where its true contact state
    begins and ends: recorded by the simulated generator; for a scripted one, its segment's
    start (after the first) and end (before the last)."""
    if demo.transition_distance is not None:
        return np.asarray(demo.transition_distance, float)
    out = np.full(len(demo.t), np.inf)
    w = np.array([1.0, 1.0, rho])
    segs = demo.true_segments
    for k, s in enumerate(segs):
        q = demo.true_poses[s.first : s.last + 1]
        ends = ([s.start] if k > 0 else []) + ([s.end] if k < len(segs) - 1 else [])
        for e in ends:
            d = np.sqrt(np.sum(((q - e) * w) ** 2, axis=1))
            out[s.first : s.last + 1] = np.minimum(out[s.first : s.last + 1], d)
    return out


def clear_of_transitions(demo, rho):
    """(N,) bool: true pose more than sigma_xy from where its state begins and ends, and not
    next to a change."""
    truth = demo.true_contacts
    n = len(truth)
    edge = np.zeros(n, dtype=bool)
    for i in range(1, n):
        if truth[i] != truth[i - 1]:
            edge[i - 1] = edge[i] = True
    return (transition_distances(demo, rho) > demo.sigma_xy) & ~edge


def model_p_state(model):
    """The model's per-frame p_state (N,) or None (formats.md optional field)."""
    p = getattr(model, "p_state", None)
    if p is None:
        obs = model.to_json()["observations"]
        if not obs or "p_state" not in obs[0]:
            return None
        p = [o.get("p_state", np.nan) for o in obs]
    return np.asarray(p, float)


def calibration(p, right, bins=10):
    """Expected calibration error of probabilities p against outcomes right (equal-width bins);
    nan when there are none."""
    p, right = np.asarray(p, float), np.asarray(right, float)
    ok = np.isfinite(p)
    p, right = p[ok], right[ok]
    if not len(p):
        return float("nan")
    b = np.minimum((p * bins).astype(int), bins - 1)
    ece = 0.0
    for k in range(bins):
        sel = b == k
        if sel.any():
            ece += sel.sum() / len(p) * abs(right[sel].mean() - p[sel].mean())
    return float(ece)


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
    clear = clear_of_transitions(demo, table.m_radius)
    free = clear & np.array([not s for s in truth])
    labelled = np.array([bool(s) for s in est])

    def rms_pos(q):
        d = q[:, :2] - demo.true_poses[:, :2]
        return float(np.sqrt(np.mean(np.sum(d**2, axis=1))) * 1e3)

    def rms_th(q):
        return float(np.degrees(np.sqrt(np.mean((q[:, 2] - demo.true_poses[:, 2]) ** 2))))

    raw, cor = rms_pos(demo.observed), rms_pos(model.corrected)
    raw_th, cor_th = rms_th(demo.observed), rms_th(model.corrected)
    return Score(
        n, acc, true_seq == model_seq, true_seq, model_seq, raw, cor, raw_th, cor_th, pen,
        clear_accuracy=float(right[clear].mean()) if clear.any() else float("nan"),
        clear_frames=int(clear.sum()),
        free_frames=int(free.sum()),
        false_contacts=int((free & labelled).sum()),
        runs3_ok=long_runs(truth) == long_runs(est),
        pos_ratio=cor / raw if raw > 0 else float("nan"),
        theta_ratio=cor_th / raw_th if raw_th > 0 else float("nan"),
        p_state=model_p_state(model),
        right=right,
    )


def frame_lines(scene, demo, model):
    """One line per frame for people: index, clear of transitions (C), distance to where the
    true state begins/ends (mm), true set | model set, corrected and raw position error (mm)."""
    from apo_contacts.contacts import format_contact_set

    table = FeatureTable(scene)
    clear = clear_of_transitions(demo, table.m_radius)
    dist = transition_distances(demo, table.m_radius)
    lines = []
    for i in range(len(demo.t)):
        est = model.segments[model.labels[i]].state
        cor = np.hypot(*(model.corrected[i] - demo.true_poses[i])[:2]) * 1e3
        raw = np.hypot(*(demo.observed[i] - demo.true_poses[i])[:2]) * 1e3
        mark = ("C" if clear[i] else " ") + ("O" if demo.outlier[i] else " ")
        lines.append(f"{i:4d} {mark} {dist[i] * 1e3:7.2f}  {format_contact_set(demo.true_contacts[i])} | "
                     f"{format_contact_set(est)}  {cor:.2f} {raw:.2f}")
    return lines
