"""C-surface selection (paper section 4.3): which contact set explains each observation.

For every observation, every feasible combination (1-3 contacts) of its detected pairs is
a candidate c-space feature. The observation is projected onto each, and each candidate
gets a cost in units of the noise variance:

    cost = d^2 / sigma^2            projection distance, Error (13) with a theta scale
         + kappa * dimension        Occam term: a higher-dimensional feature always fits
                                    closer (a facet contains its edges), so without it
                                    minimum distance would never choose the edge
         + (penetration / sigma)^2  soft form of "discard projections that collide"
         + (violation / sigma)^2    soft form of "discard infeasible ones" (validity range)

Candidates past ``reject`` sigmas of penetration or violation are discarded outright.
Free space is always a candidate (distance 0, dimension 3). Segmentation (segment.py)
then picks one state per observation from these costs.
"""

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from apo_contacts.collision import penetration_depth
from apo_contacts.contacts import reduce_contacts
from apo_cspace.features import InfeasibleContactSet
from apo_cspace.features.batch import project_many
from apo_cspace.numeric import config_distance

FREE = frozenset()


@dataclass(frozen=True)
class SelectionParams:
    """Noise model and weights of the selection cost (see module docstring)."""

    sigma: float = 0.0005  # effective observation noise in the config metric (m)
    kappa: float = 4.0  # cost per c-space dimension, in sigma^2 units
    reject: float = 6.0  # hard limit on penetration / validity violation, in sigmas
    max_contacts: int = 3

    @staticmethod
    def from_noise(sigma_xy, sigma_theta, rho, **kw):
        """Parameters for a tracker with per-axis noise sigma_xy (m) and sigma_theta (rad)."""
        return SelectionParams(sigma=float(np.hypot(sigma_xy, rho * sigma_theta)), **kw)


@dataclass
class Candidates:
    """Per-observation candidate states and their costs (sparse)."""

    states: list  # distinct contact sets (frozenset), index = state id; 0 is free space
    frame_state: np.ndarray  # (K,) state id of each candidate entry
    frame_index: np.ndarray  # (K,) observation index of each entry
    cost: np.ndarray  # (K,) cost
    distance: np.ndarray  # (K,) projection distance (m)


def candidate_sets(pairs, table, max_contacts=3, memo=None):
    """Distinct reduced contact sets from subsets (size 1..max_contacts) of detected pairs.

    Subsets that only restate an ee or vv contact (two ve of one moving edge's ends on one
    fixed edge, a vertex on two adjacent edges, ...) are left out: they define the same
    feature, and the reduced contact set names it by its ee or vv contact. ``memo`` (a dict)
    keeps each combination's verdict: neighbouring frames detect mostly the same pairs.
    """
    pairs = sorted(set(pairs))
    memo = {} if memo is None else memo
    out = set()
    for k in range(1, min(max_contacts, len(pairs)) + 1):
        for combo in combinations(pairs, k):
            if combo not in memo:
                memo[combo] = _candidate(combo, table)
            if memo[combo] is not None:
                out.add(memo[combo])
    return out


def _candidate(combo, table):
    """The reduced set of one combination of pairs, or None when it restates or reduces."""
    if any(restates_ee_or_vv(a, b, table) for a, b in combinations(combo, 2)):
        return None
    reduced = reduce_contacts(combo, table)
    return reduced if len(reduced) == len(combo) else None  # one that reduces is a smaller one


def restates_ee_or_vv(a, b, table):
    """True if contacts a and b together can only hold as an ee or a vv contact."""
    if a.kind == b.kind == "ve":
        if a.fixed == b.fixed:
            return a.moving in table.moving_vertex_neighbours(b.moving)
        return a.moving == b.moving and a.fixed in table.fixed_edges_adjacent(b.fixed)
    if a.kind == b.kind == "ev":
        if a.moving == b.moving:
            return a.fixed in table.fixed_vertex_neighbours(b.fixed)
        return a.fixed == b.fixed and a.moving in table.moving_edges_adjacent(b.moving)
    if {a.kind, b.kind} == {"ve", "ev"}:
        ve, ev = (a, b) if a.kind == "ve" else (b, a)
        return ve.moving in table.moving_edge_vertices(ev.moving) and ev.fixed in table.fixed_edge_vertices(ve.fixed)
    return False


def score_candidates(table, features, poses, pairs_per_pose, params, window=2):
    """Project each observation onto each of its candidate features and cost them.

    ``features`` is a FeatureCache (features.get(contacts) -> Feature). A frame is also
    scored against the candidate sets of the ``window`` frames on either side, so a pair
    that noise pushed just past a detection threshold for a frame is still considered.
    All candidate features are projected in one stacked pass (features.batch).
    """
    poses = np.atleast_2d(poses)
    n = len(poses)
    by_set = {FREE: set(range(n))}
    memo = features.candidate_memo  # the same detected pairs recur over frames and logs
    for i, pairs in enumerate(pairs_per_pose):
        near = range(max(0, i - window), min(n, i + window + 1))
        key = (frozenset(pairs), params.max_contacts)
        if key not in memo:
            memo[key] = candidate_sets(key[0], table, params.max_contacts, features.reduce_memo)
        for cs in memo[key]:
            by_set.setdefault(cs, set()).update(near)
    # sorted: states get the same ids in every process (set order depends on string hashing,
    # and ties in the Viterbi cost are broken by state id)
    order = sorted(by_set, key=state_order)
    built = {}
    for cs in sorted(order, key=len):  # smaller sets first: an infeasible one rules out its supersets
        try:
            built[cs] = features.get(cs)
        except InfeasibleContactSet:
            continue
    feats = [built[cs] for cs in order if cs in built]
    frames = [sorted(by_set[cs]) for cs in order if cs in built]
    owner = np.repeat(np.arange(len(feats)), [len(f) for f in frames])
    fi = np.concatenate(frames).astype(int)
    # every candidate set's projections in one stacked pass, and one penetration call
    # (per-set calls were mostly Python overhead)
    q, d, viol, usable = _project(table, feats, poses[fi], owner, params)
    pen = np.full(len(q), np.inf)
    if np.any(usable):
        pen[usable] = penetration_depth(table, q[usable])
    dim = np.array([f.dimension for f in feats])[owner]
    keep, cost = _costs(d, viol, pen, usable, dim, params)
    used = np.zeros(len(feats), dtype=bool)
    used[owner[keep]] = True
    used[0] = True  # free space (never infeasible) is state 0
    state_id = np.cumsum(used) - 1
    states = [f.contacts for f, u in zip(feats, used, strict=True) if u]
    return Candidates(states, state_id[owner[keep]], fi[keep], cost[keep], d[keep])


def state_order(contacts):
    """Sort key of contact sets: states are numbered in this order (free space first)."""
    return sorted((c.kind, c.moving, c.fixed) for c in contacts)  # Contact's own order, cheaper


def score_set(table, features, cs, poses, params):
    """Cost of explaining each pose (K, 3) by contact set cs -> (keep (K,), cost (K,), distance (K,))."""
    q, d, viol, keep0, dim = project_set(table, features, cs, poses, params)
    pen = np.full(len(q), np.inf)
    if np.any(keep0):
        pen[keep0] = penetration_depth(table, q[keep0])
    keep, cost = _costs(d, viol, pen, keep0, dim, params)
    return keep, cost, d


def project_set(table, features, cs, poses, params):
    """Projections of poses onto cs's feature -> (q, distance, validity violation, usable, dimension).

    Edges: the metric-nearest point (the in-slice one is far off near the class-3 pole).
    Facets: the paper's in-slice projection, as the path fit uses (pathfit.py).
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    k = len(poses)
    try:
        feat = features.get(cs)
    except InfeasibleContactSet:
        return np.zeros((k, 3)), np.full(k, np.inf), np.full(k, np.inf), np.zeros(k, dtype=bool), 0
    q, d, viol, usable = _project(table, [feat], poses, np.zeros(k, dtype=int), params)
    return q, d, viol, usable, feat.dimension


def _project(table, feats, poses, owner, params):
    """Stacked projections (features.batch) -> (q, distance, validity violation, usable)."""
    q, margin = project_many(feats, poses, owner)
    d = config_distance(q, poses, table.m_radius)
    viol = np.maximum(0.0, -margin)  # q lies on the feature: no second projection
    usable = np.all(np.isfinite(q), axis=1) & (viol < params.reject * params.sigma)
    return q, d, viol, usable


def _costs(d, viol, pen, usable, dim, params):
    keep = usable & (pen < params.reject * params.sigma)
    cost = np.where(keep, (d**2 + pen**2 + viol**2) / params.sigma**2 + params.kappa * dim, np.inf)
    return keep, cost
