"""Contact states as the segmentation sees them: the contacts a set implies, the contact
events between two states, which states can follow each other, and the name of a c-space
vertex (the set of every contact holding there)."""

import numpy as np

from apo_contacts.contacts import Contact, reduce_contacts
from apo_contacts.detect import true_contacts
from apo_cspace.features import InfeasibleContactSet
from apo_cspace.pathclear import VERTEX_CONTACT_EPS
from apo_cspace.segment import transition_steps
from apo_cspace.select import restates_ee_or_vv


def state_steps(table, features, states):
    """Contact events of each change between the candidate states (segment.transition_steps)."""
    return transition_steps(states, lambda cs: with_implied(table, cs),
                            lambda a, b: _features_meet(table, features, a, b), features.steps_memo)


def _features_meet(table, features, a, b):
    """True if the part can pass from contact set a to b in one event: they differ in one
    contact point moving onto neighbouring elements (a vertex sliding over a corner, a
    vertex on a vertex turning flush), and some configuration makes both (the feature of
    their union exists). Two contacts at different places, one lost as the other is made
    (one wall of a hole for the other), are two events even where both can hold."""
    if len(a) != len(b):  # most pairs: one contact each way needs equal sizes
        return False
    lost, gained = a - b, b - a
    if not (len(lost) == len(gained) == 1 and _same_place(table, *lost, *gained)):
        return False
    union = list(a | b)  # not reduced: an ee contact "implies" the vv at its ends
    if restates_ee_or_vv(*lost, *gained, table):
        return True  # they meet where the vv or ee contact they make holds
    if any(restates_ee_or_vv(x, y, table) for i, x in enumerate(union) for y in union[i + 1:]):
        return False
    try:
        features.get(frozenset(union))
    except InfeasibleContactSet:
        return False
    return True


def adjacency(table, features, states, steps):
    """adjacent(a, b) for state ids: whether the part can pass from states[a] to states[b] with
    no time in between. One contact event can; two (one contact lost, another made) only where
    the two states' features meet, i.e. where the feature of their union exists: elsewhere the
    part must have moved through their common contacts' state for a while."""
    def adjacent(a, b):
        if steps[a, b] <= 1:
            return True
        try:
            features.get(reduce_contacts(states[a] | states[b], table))
        except InfeasibleContactSet:
            return False
        return True

    return adjacent


def _same_place(table, c, d):
    """True if contacts c and d are on incident elements of both parts (the same element,
    a vertex and an edge ending there, or two edges sharing a vertex)."""
    def incident(x, x_vertex, y, y_vertex, edge_vertices):
        if x_vertex and y_vertex:
            return x == y
        if x_vertex or y_vertex:
            v, e = (x, y) if x_vertex else (y, x)
            return v in edge_vertices(e)
        return x == y or bool(set(edge_vertices(x)) & set(edge_vertices(y)))

    return (incident(c.moving, c.kind[0] == "v", d.moving, d.kind[0] == "v", table.moving_edge_vertices)
            and incident(c.fixed, c.kind[1] == "v", d.fixed, d.kind[1] == "v", table.fixed_edge_vertices))


def named_state(table, features, state, pose):
    """(contact set, feature) of a segment, a c-space vertex named by all contacts that hold there.

    Several candidate sets define the same c-space vertex (a peg seated in a corner is
    {ee, ee}, and also {ee, ve} of one end vertex on the floor); the reduced contact set
    of formats.md is the set of every contact holding at that configuration.
    """
    feat = features.get(state)
    if feat.dimension != 0:
        return state, feat
    q = feat.project(np.asarray(pose, dtype=float)[None])
    exact = frozenset(true_contacts(table, q, eps=VERTEX_CONTACT_EPS)[0])
    if exact != state and state <= with_implied(table, exact):
        try:
            full = features.get(exact)
        except InfeasibleContactSet:
            return state, feat
        if full.dimension == 0 and np.allclose(full.project(q), q, atol=1e-9):
            return exact, full
    return state, feat


def with_implied(table, contacts):
    """A reduced contact set together with the contacts its ee and vv contacts imply."""
    out = set(contacts)
    for c in contacts:
        if c.kind == "ee":
            mv, fv = table.moving_edge_vertices(c.moving), table.fixed_edge_vertices(c.fixed)
            out |= {Contact("ve", v, c.fixed) for v in mv} | {Contact("ev", c.moving, v) for v in fv}
        elif c.kind == "vv":
            out |= {Contact("ve", c.moving, e) for e in table.fixed_vertex_edges(c.fixed)}
            out |= {Contact("ev", e, c.fixed) for e in table.moving_vertex_edges(c.moving)}
    return frozenset(out)
