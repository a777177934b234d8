"""Contact states decided by evidence over time: a hidden Markov model over contact sets.

Read in four steps, each a function on arrays (after hmmlearn's score_samples / decode):

1. ``states``: what can be true at each frame. Free space at every frame; every contact
   set formed by the pairs detected within the scene's tolerances (select.candidate_sets)
   at the frames within ``reach`` of a detection; the several names of one c-space vertex
   are one state.
2. ``evidence``: log-likelihood (N, S) of each frame under each state, from a stated noise
   model and a motion model. Under state s the true pose lies on s's c-space feature and
   moves smoothly along it; the observation is the true pose plus isotropic Gaussian noise
   of ``sigma`` (config metric, theta scaled by the part's radius). So a frame pays

       d^2 / sigma^2                         its distance to the feature (pinned coordinates),
                                             penetration and validity violation likewise
     + |p - p_hat|^2 / (sigma^2 (1 + v + m)) how far its projection p is from where a locally
                                             smooth motion on the feature, fitted to the
                                             neighbouring frames' projections, puts it
     + k log(1 + v) + k occam                the k = dimension free coordinates are known only
                                             to the fit's variance sigma^2 (1 + v), and each
                                             has the Occam factor of its two line parameters

   (the log-likelihood is -1/2 of that plus a constant). Free space is the feature of
   dimension 3: it pays how well a smooth free motion explains the frames, a contact pays
   for its distance, and a pose near a surface is in contact only when the frames around it
   lie on it better than a free motion through them does. The smooth fit is a local line
   in time over ``MotionModel.width`` frames on the left, on the right or on both sides
   (the motion is smooth at least on one side of a contact event: a mixture of the three);
   it leaves out the frame itself and frames flagged as outliers. ``m`` (motion_misfit) is
   how much worse than the noise the observations' own fit is around the frame (a fast or
   curving leg at this frame rate): it widens every state's prediction alike. An outlier
   (a frame no state explains within ``outlier_sigmas``) has probability ``outlier_rate``
   under every state.
3. ``transitions``: what can follow what, at what prior cost. A state is left with
   probability ``events / N`` per frame, split evenly over the states one contact event
   away (states.state_steps); a state two events away (neither set contains the other,
   their features meet) costs that probability squared; a change between states whose
   features do not meet must pass through their common contacts' state when that is a
   state (forbidden directly), else it costs two events.
4. ``decide``: posteriors by forward-backward (scaled, Rabiner), the path by the posterior
   Viterbi rule (the allowed sequence of most probable states frame by frame, which
   maximises the expected number of frames right); a run of at most the fit window on a
   c-space vertex between two states that meet there is a passage, given to its neighbours.
   Per frame ``p_state`` and ``alternatives``; per run the probability that its state holds
   over the whole run (``confidence``).

Every step is linear in the number of frames (times the states per frame and the fit
window); memory is (N, S). Calibration and accuracy: estimator_eval (tuning seeds).
"""

from dataclasses import dataclass

import numpy as np

from apo_contacts.collision import penetration_depth
from apo_contacts.contacts import reduce_contacts
from apo_cspace.boundary import merge_passed_vertices
from apo_cspace.features import InfeasibleContactSet
from apo_cspace.features.base import unwrap_to
from apo_cspace.features.batch import project_many
from apo_cspace.select import FREE, candidate_sets, state_order
from apo_cspace.states import adjacency, with_implied


@dataclass(frozen=True)
class NoiseModel:
    """Observation noise (config metric) and how rare outliers are."""

    sigma: float  # m, per coordinate (x, y, rho * theta)
    outlier_rate: float = 0.01  # prior probability that a frame is an outlier
    outlier_sigmas: float = 7.0  # an outlier's log-likelihood equals that of a 7-sigma miss
    reject: float = 6.0  # projections penetrating / invalid by more sigmas are not the state
    temperature: float = 1.0  # evidence divided by this (neighbouring frames' fits are shared)


@dataclass(frozen=True)
class MotionModel:
    """The part's motion on a feature is locally a straight line in time."""

    # frames on each side used by the local fit: 0.6 sqrt(N), within [4, 15] (a longer log of
    # the same motion is sampled more densely: the window spans a similar time)
    half_width: int = None
    # Occam factor of a free coordinate: the local line's two parameters (value, velocity),
    # each known to sigma_post out of a prior range of prior_range * sigma_post, paid once per
    # window of 2 w + 1 frames: 2 * 2 log(prior_range) / (2 w + 1) per frame and free
    # coordinate, in sigma^2 units (a free hand rarely follows a surface within the noise).
    prior_range: float = 10.0
    # m: how much of the local line's misfit on a fast or kinked motion (motion_misfit) counts
    # in the Occam factor: a free coordinate is never vaguer than a uniform over this room,
    # variance room^2 / 3. 0: the misfit widens the fit term only (it is the line's error, shared
    # by every state's free coordinates); on the simulated tuning seeds 0 is best (400 frames,
    # 0.5 mm: 0.92 of clear frames right against 0.72 with the scene's ve tolerance), the scripted
    # 64-frame demonstrations want the tolerance (100 % against 94 %)
    room: float = 0.0

    def width(self, n):
        return self.half_width or int(np.clip(round(0.6 * np.sqrt(n)), 4, 15))

    def occam(self, n):
        return 4.0 * np.log(self.prior_range) / (2 * self.width(n) + 1)


@dataclass(frozen=True)
class TransitionModel:
    events: float = 8.0  # expected contact events in a demonstration
    max_rate: float = 0.05  # per-frame leaving probability at most this (short logs)


@dataclass(frozen=True)
class HMMParams:
    noise: NoiseModel
    motion: MotionModel = MotionModel()
    transitions: TransitionModel = TransitionModel()
    reach: int = 3  # frames around a detection at which its contact sets are states
    max_contacts: int = 3
    # The probabilities reported (p_state, alternatives, confidence) are the posteriors
    # tempered by this (p^(1/T), renormalised; the decision uses them untempered): on the
    # simulated tuning seeds the posteriors are overconfident (ECE of p_state on clear frames,
    # 64 frames: 0.14 at 1, 0.05 at 3), the noise and motion model being only approximately
    # right there (theta noise, fast legs). Where the noise model holds exactly (the scripted
    # generator) 3 makes them underconfident (ECE 0.006 at 1, 0.11 at 3).
    report_temperature: float = 3.0


@dataclass
class Decision:
    """The estimator's output for N frames and S states."""

    states: list  # contact sets (state 0 free)
    labels: np.ndarray  # (N,) Viterbi state per frame
    posterior: np.ndarray  # (N, S) p(state at frame | all frames)
    outlier: np.ndarray  # (N,) bool: the chosen state explains the frame only as an outlier
    runs: list  # [(state id, first, last)]
    confidence: list  # per run: p(its state holds over the whole run)
    loglik: np.ndarray  # (N, S) evidence (for inspection)


# --- 1. states ------------------------------------------------------------------------------

def states(table, features, poses, pairs_per_pose, reach=3, max_contacts=3):
    """(contact sets, per state the sorted frames where it is a candidate, built features)."""
    n = len(poses)
    by_set = {FREE: set(range(n))}
    memo = features.candidate_memo
    for i, pairs in enumerate(pairs_per_pose):
        key = (frozenset(pairs), max_contacts)
        if key not in memo:
            memo[key] = candidate_sets(key[0], table, max_contacts, features.reduce_memo)
        if memo[key]:
            near = range(max(0, i - reach), min(n, i + reach + 1))
            for cs in memo[key]:
                by_set.setdefault(cs, set()).update(near)
    built = {}
    for cs in sorted(by_set, key=len):
        try:
            built[cs] = features.get(cs)
        except InfeasibleContactSet:
            continue
    order = sorted(built, key=state_order)
    # one c-space vertex has several contact-set names (a peg seated in a corner is {ee, ee}
    # and {ee, ve}): one state, its frames the union (states.named_state names it)
    kept, seen = [], {}
    for cs in order:
        f = built[cs]
        key = _vertex_key(f) if f.dimension == 0 else None
        if key is not None and key in seen:
            by_set[seen[key]] |= by_set[cs]
            continue
        if key is not None:
            seen[key] = cs
        kept.append(cs)
    return kept, [np.array(sorted(by_set[cs]), dtype=int) for cs in kept], [built[cs] for cs in kept]


def _vertex_key(feature):
    c = np.asarray(feature.candidates, dtype=float)
    c = np.column_stack([c[:, 0], c[:, 1], np.mod(c[:, 2], 2 * np.pi)])
    return tuple(sorted(map(tuple, np.round(c, 9))))


# --- 2. evidence ----------------------------------------------------------------------------

@dataclass
class Projections:
    """Every (frame, state) entry's projection onto the state's feature, and what it costs
    without the motion model: distance, penetration and validity violation (sigma^2 units)."""

    owner: np.ndarray  # (M,) state of each entry (sorted)
    frame: np.ndarray  # (M,) its frame
    z: np.ndarray  # (M, 3) projection in metric coordinates (x, y, rho theta)
    pinned: np.ndarray  # (M,) (d^2 + penetration^2 + violation^2) / sigma^2
    usable: np.ndarray  # (M,) bool: within the noise model's reject limits
    dims: np.ndarray  # (M,) dimension of the state's feature


def project(table, feats, frames, poses, noise):
    """Projections of each state's frames onto its feature (features.batch, one pass)."""
    rho = table.m_radius
    owner = np.repeat(np.arange(len(feats)), [len(f) for f in frames])
    fi = np.concatenate(frames)
    q, margin = project_many(feats, poses[fi], owner)
    q[:, 2] = unwrap_to(q[:, 2], poses[fi, 2])
    ok = np.all(np.isfinite(q), axis=1)
    q[~ok] = poses[fi[~ok]]
    d2 = _metric2(q - poses[fi], rho)
    viol = np.maximum(0.0, -margin)
    contact = owner > 0
    pen = np.zeros(len(q))
    # one penetration query: the contact entries' projections and the observations (free space)
    depth = penetration_depth(table, np.concatenate([q[contact & ok], poses]))
    pen[contact & ok] = depth[: int(np.sum(contact & ok))]
    pen[~contact] = depth[int(np.sum(contact & ok)) :][fi[~contact]]
    limit = noise.reject * noise.sigma
    usable = ok & (viol < limit) & ((pen < limit) | ~contact)
    z = np.column_stack([q[:, 0], q[:, 1], rho * q[:, 2]])
    dims = np.array([f.dimension for f in feats])[owner]
    return Projections(owner, fi, z, (d2 + pen**2 + viol**2) / noise.sigma**2, usable, dims)


def evidence(proj, t, n_states, params, outlier=None):
    """((N, S) log-likelihood of each frame under each state with the outlier mixture, the
    same without it); -inf where a state is not a candidate. See the module text.
    ``outlier`` (N,) bool: frames left out of the smooth fits."""
    n = len(t)
    noise, motion = params.noise, params.motion
    excluded = np.zeros(n, dtype=bool) if outlier is None else outlier
    w, sig2 = motion.width(n), noise.sigma**2
    misfit = motion_misfit(proj, t, excluded, w, sig2)
    cap = (motion.room / noise.sigma) ** 2 / 3.0
    smooth = _smooth_cost(proj.z, proj.owner, proj.frame, t, excluded, proj.dims, w, sig2, misfit[proj.frame], cap=cap)
    cost = proj.pinned + smooth + motion.occam(n) * proj.dims
    own = np.where(proj.usable, -0.5 * cost / noise.temperature, -np.inf)
    floor = -0.5 * (noise.outlier_sigmas**2 + 3.0) / noise.temperature + np.log(noise.outlier_rate)
    mixed = np.logaddexp(own + np.log1p(-noise.outlier_rate), floor)
    ll = np.full((n, n_states), -np.inf)
    raw = np.full((n, n_states), -np.inf)
    ll[proj.frame, proj.owner] = np.where(proj.usable, mixed, -np.inf)
    raw[proj.frame, proj.owner] = own
    return ll, raw


def motion_misfit(proj, t, excluded, w, sig2):
    """(N,) extra variance (in sigma^2) of the local line's prediction where the motion is not
    locally a line at this frame rate (a fast, curving leg; the kink of a contact event):
    the running median over the fit window of how much the observations' own two-sided
    prediction misses beyond the noise model, r^2 / (3 sigma^2) - (1 + v), at least 0.
    Every state's smooth fit at the frame gets it, so no state is charged for the motion."""
    n = len(t)
    sel = np.flatnonzero(proj.owner == 0)  # free space: the observations themselves, every frame
    r2, v = _smooth_cost(proj.z[sel], proj.owner[sel], proj.frame[sel], t, excluded, proj.dims[sel], w, sig2,
                         centred=True)
    excess = np.full(n, np.nan)
    excess[proj.frame[sel]] = r2 / (3.0 * sig2) - (1.0 + v)
    excess[excluded] = np.nan
    pad = np.concatenate([np.full(w, np.nan), excess, np.full(w, np.nan)])
    windows = np.lib.stride_tricks.sliding_window_view(pad, 2 * w + 1)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            med = np.nanmedian(windows, axis=1)
    return np.maximum(np.nan_to_num(med, nan=0.0), 0.0)


def _metric2(dq, rho):
    return dq[:, 0] ** 2 + dq[:, 1] ** 2 + (rho * dq[:, 2]) ** 2


def _smooth_cost(z, owner, fi, t, excluded, dims, w, sig2, misfit=None, centred=False, cap=np.inf):
    """Per entry: -2 log of the mixture (left, right, both sides) of the local-line predictive
    densities of its own projection z, its k = dims free coordinates (constant left out).

    Entries of one state are laid out on a slab over its frame range, so a neighbour at
    offset k is slab index + k (no search); the line fit's moments are sums over offsets.
    """
    m = len(z)
    first = np.full(owner.max() + 1, np.iinfo(int).max)
    last = np.full(owner.max() + 1, -1)
    np.minimum.at(first, owner, fi)
    np.maximum.at(last, owner, fi)
    size = np.maximum(last - first + 1, 0)
    base = np.concatenate([[0], np.cumsum(size)[:-1]])
    slot = base[owner] + fi - first[owner]
    total = int(size.sum())
    zs = np.zeros((total, 3))
    have = np.zeros(total, dtype=bool)
    zs[slot] = z
    have[slot] = ~excluded[fi]
    ts = np.zeros(total)
    st = np.repeat(np.arange(len(size)), size)
    frame = np.arange(total) - np.repeat(base, size) + np.repeat(first, size)
    ts[:] = t[np.minimum(frame, len(t) - 1)]
    sums = {side: [np.zeros(m) for _ in range(3)] + [np.zeros((m, 3)) for _ in range(2)] for side in (-1, 1)}
    for side in (-1, 1):
        s0, s1, s2, sz, stz = sums[side]
        for k in range(1, w + 1):
            nb = slot + side * k
            inside = (nb >= 0) & (nb < total)
            nb = np.where(inside, nb, 0)
            use = inside & (st[nb] == owner) & have[nb]
            tau = np.where(use, ts[nb] - t[fi], 0.0)
            u = use.astype(float)
            s0 += u
            s1 += u * tau
            s2 += u * tau * tau
            sz += u[:, None] * zs[nb]
            stz += (u * tau)[:, None] * zs[nb]
    both = [a + b for a, b in zip(sums[-1], sums[1], strict=True)]
    if centred:  # (r^2, v) of the two-sided fit, for motion_misfit
        return _predictive(z, *both, dims, sig2, None, parts=True)
    terms = []
    for parts in (sums[-1], sums[1], both):
        terms.append(_predictive(z, *parts, dims, sig2, misfit, cap=cap))
    terms = np.array(terms)  # (3, m) costs (inf where a side has no frame)
    finite = np.isfinite(terms)
    best = np.where(finite.any(axis=0), np.where(finite, terms, np.inf).min(axis=0), 0.0)
    avail = finite.sum(axis=0)
    mix = np.where(finite, np.exp(-0.5 * (terms - best[None])), 0.0).sum(axis=0)
    cost = best - 2.0 * np.log(np.maximum(mix, 1e-300)) + 2.0 * np.log(np.maximum(avail, 1))
    return np.where(avail > 0, cost, dims * np.log(1.0 + 4.0))  # no neighbour: a weak prior


def _predictive(z, s0, s1, s2, sz, stz, dims, sig2, misfit=None, parts=False, cap=np.inf):
    """Cost of z under the local line through its neighbours: r^2 / (sigma^2 (1 + v)) + k log(1 + v),
    v the line's variance at the frame (in sigma^2); ``misfit`` (motion_misfit) widens the first term."""
    det = s0 * s2 - s1 * s1
    line = (s0 >= 2) & (det > 1e-12 * np.maximum(s0 * s2, 1e-300))
    safe = np.where(line, det, 1.0)
    a_line = (s2[:, None] * sz - s1[:, None] * stz) / safe[:, None]
    v_line = s2 / safe
    s0_safe = np.maximum(s0, 1.0)
    a_const = sz / s0_safe[:, None]
    v_const = 1.0 / s0_safe
    a = np.where(line[:, None], a_line, a_const)
    v = np.where(line, v_line, v_const)
    r2 = np.sum((z - a) ** 2, axis=1)
    if parts:
        return np.where(s0 >= 1, r2, np.nan), v
    # the misfit widens the prediction: a fast or kinked motion is predicted worse, for every
    # state's free coordinates; what a pinned coordinate saves is bounded by the room it has
    m = 0.0 if misfit is None else misfit
    cost = r2 / (sig2 * (1.0 + v + m)) + dims * np.log1p(v + np.minimum(m, cap))
    return np.where(s0 >= 1, cost, np.inf)


# --- 3. transitions -------------------------------------------------------------------------

def transitions(table, features, state_sets, steps, n, params):
    """(S, S) log transition probabilities (see the module text)."""
    tm = params.transitions
    rate = min(tm.max_rate, tm.events / max(n, 1))
    kind = _change_kinds(table, features, state_sets, steps)  # 1 or 2 events, 0 stay, -1 never
    with np.errstate(divide="ignore"):
        logt = np.where(kind > 0, kind * np.log(rate), -np.inf)
    targets = np.maximum(1, np.sum(kind == 1, axis=1))
    logt -= np.log(targets)[:, None]
    leave = np.exp(np.where(kind > 0, logt, -np.inf)).sum(axis=1)
    np.fill_diagonal(logt, np.log1p(-np.minimum(leave, 0.5)))
    return logt


def _change_kinds(table, features, state_sets, steps):
    """(S, S) int: 0 on the diagonal, 1 for one contact event, 2 for two (features meet, or
    no common state to pass through among the states), -1 where the change must pass through
    their common contacts' state and that is a state. Kept per scene and state list."""
    memo = features.__dict__.setdefault("change_kind_memo", {})
    key = tuple(state_sets)
    hit = memo.get(key)
    if hit is not None:
        return hit
    kind = np.where(np.asarray(steps) <= 1, 1, 2).astype(np.int8)
    np.fill_diagonal(kind, 0)
    adjacent = adjacency(table, features, state_sets, steps)
    index = {s: i for i, s in enumerate(state_sets)}
    implied = [with_implied(table, cs) for cs in state_sets]
    for a, b in zip(*np.nonzero(kind == 2), strict=True):
        if a < b and not adjacent(a, b):
            common = reduce_contacts(implied[a] & implied[b], table)
            if common in index:
                kind[a, b] = kind[b, a] = -1
    if len(memo) > 256:
        memo.clear()
    memo[key] = kind
    return kind


# --- 4. decision ----------------------------------------------------------------------------

def forward_backward(ll, logt, log_start=None):
    """(log alpha, log beta, log likelihood of the data) of an HMM with per-frame evidence ll.

    Scaled recursions in probability space (Rabiner): each frame's evidence relative to its
    best state, each alpha normalised; the logs of the scales give back the log values.
    """
    n, k = ll.shape
    start = np.full(k, 1.0 / k) if log_start is None else np.exp(log_start)
    trans = np.exp(logt)
    top = np.max(ll, axis=1)
    top = np.where(np.isfinite(top), top, 0.0)
    emit = np.exp(ll - top[:, None])
    alpha = np.empty((n, k))
    scale = np.empty(n)
    a = start * emit[0]
    for i in range(n):
        if i:
            a = (alpha[i - 1] @ trans) * emit[i]
        c = a.sum()
        if not c > 0:  # nothing reachable explains the frame: restart from its evidence
            a, c = emit[i] / k, emit[i].sum() / k
        alpha[i] = a / c
        scale[i] = c
    beta = np.empty((n, k))
    beta[-1] = 1.0
    for i in range(n - 2, -1, -1):
        b = trans @ (emit[i + 1] * beta[i + 1])
        beta[i] = b / scale[i + 1]
    log_scale = np.log(scale) + top
    total = float(np.sum(log_scale))
    with np.errstate(divide="ignore"):  # alpha_hat * beta_hat is the posterior
        la = np.log(alpha) + np.cumsum(log_scale)[:, None]
        lb = np.log(beta) + (total - np.cumsum(log_scale))[:, None]
    return la, lb, total


def viterbi(ll, logt, log_start=None):
    n, k = ll.shape
    start = np.full(k, -np.log(k)) if log_start is None else log_start
    acc = start + ll[0]
    back = np.zeros((n, k), dtype=np.int32)
    for i in range(1, n):
        via = acc[:, None] + logt
        best = np.argmax(via, axis=0)
        back[i] = best
        acc = via[best, np.arange(k)] + ll[i]
    labels = np.empty(n, dtype=np.int32)
    labels[-1] = int(np.argmax(acc))
    for i in range(n - 1, 0, -1):
        labels[i - 1] = back[i, labels[i]]
    return labels


def runs_of(labels):
    out, start = [], 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            out.append((int(labels[start]), start, i - 1))
            start = i
    return out


def _tempered(p, temperature):
    """A probability p of an event against its complement, tempered by ``temperature``."""
    a, b = p ** (1.0 / temperature), (1.0 - p) ** (1.0 / temperature)
    return float(a / (a + b)) if a + b > 0 else p


def run_confidence(la, lb, total, ll, logt, run):
    """p(the state holds at every frame of the run | all frames)."""
    sid, a, b = run
    stay = logt[sid, sid] * (b - a) + float(np.sum(ll[a + 1 : b + 1, sid]))
    return float(np.exp(min(0.0, la[a, sid] + stay + lb[b, sid] - total)))


def decide(ll, raw, logt, state_sets, passage=None, report_temperature=1.0):
    """Posteriors, the posterior Viterbi path and its runs; ``passage(runs)`` -> runs with the
    passages through a c-space vertex given to the states on either side (see estimate)."""
    la, lb, total = forward_backward(ll, logt)
    with np.errstate(invalid="ignore"):
        post = np.nan_to_num(np.exp(la + lb - total))
    post /= np.maximum(post.sum(axis=1, keepdims=True), 1e-300)
    # posterior Viterbi: the allowed path of the most probable states frame by frame (it
    # maximises the expected number of frames right; the plain Viterbi path is the single
    # most probable sequence, which a detour through a state for a few frames loses to
    # because its boundaries can lie anywhere: many paths, each less probable)
    with np.errstate(divide="ignore"):
        labels = viterbi(np.log(post), np.where(np.isfinite(logt), 0.0, -np.inf))
    runs = runs_of(labels)
    if passage is not None:
        runs = passage(runs)
        for sid, a, b in runs:
            labels[a : b + 1] = sid
    conf = [_tempered(run_confidence(la, lb, total, ll, logt, r), report_temperature) for r in runs]
    if report_temperature != 1.0:
        post = post ** (1.0 / report_temperature)
        post /= np.maximum(post.sum(axis=1, keepdims=True), 1e-300)
    idx = np.arange(len(labels))
    outlier = raw[idx, labels] < ll[idx, labels] - np.log(2.0)  # the outlier floor dominates
    return Decision(state_sets, labels, post, outlier, runs, conf, ll)


def estimate(table, features, t, poses, pairs_per_pose, params, progress=None):
    """The four steps on one demonstration -> Decision."""
    from apo_cspace.states import state_steps

    report = progress or (lambda stage, done, total: None)
    n = len(t)
    state_sets, frames, feats = states(table, features, poses, pairs_per_pose, params.reach, params.max_contacts)
    steps = state_steps(table, features, state_sets)
    proj = project(table, feats, frames, poses, params.noise)
    report("evidence", n, n)
    ll, raw = evidence(proj, t, len(state_sets), params)
    # frames no state explains: left out of the smooth fits, evidence again
    outlier = np.max(raw, axis=1) < -0.5 * params.noise.outlier_sigmas**2 / params.noise.temperature
    if outlier.any():
        ll, raw = evidence(proj, t, len(state_sets), params, outlier)
    logt = transitions(table, features, state_sets, steps, n, params)
    # A part moving from A to C where A's lost contact and C's gained one meet (a vertex
    # sliding over a corner into flush contact) is within the noise of that c-space vertex
    # for a few frames, slower than the fit window resolves: a run of at most the window on
    # such a vertex (or on states implying A | C) between them is a passage, not a segment.
    width = params.motion.width(n)
    implied = lambda cs: with_implied(table, cs)  # noqa: E731
    decision = decide(ll, raw, logt, state_sets,
                      lambda runs: merge_passed_vertices(runs, state_sets, width, implied), params.report_temperature)
    report("decision", n, n)
    return decision


def alternatives(posterior, i, label, state_sets, floor=0.01, most=3):
    """[(contact set, p)] of frame i's other states above ``floor``, most likely first."""
    p = posterior[i]
    order = np.argsort(-p)
    return [(state_sets[k], float(p[k])) for k in order[: most + 1] if k != label and p[k] >= floor][:most]
