"""Contacts between features, their names (formats.md) and the reduced contact set."""

import weakref
from dataclasses import dataclass

KINDS = ("ve", "ev", "vv", "ee")


@dataclass(frozen=True, order=True)
class Contact:
    """One feature pair in contact: ``kind`` in KINDS, feature names like ``peg/v0``, ``left/e2``."""

    kind: str
    moving: str
    fixed: str

    def to_json(self):
        return {"kind": self.kind, "moving": self.moving, "fixed": self.fixed}

    @staticmethod
    def from_json(d):
        return Contact(d["kind"], d["moving"], d["fixed"])

    def __str__(self):
        return f"{self.kind}:{self.moving}|{self.fixed}"

    def __hash__(self):
        # contacts key every set, memo and cache of the engine: the dataclass hash rebuilt a
        # tuple on each of ~6000 calls per model; kept once computed (and never pickled, as
        # string hashes differ between processes)
        h = self.__dict__.get("_hash")
        if h is None:
            h = hash((self.kind, self.moving, self.fixed))
            object.__setattr__(self, "_hash", h)
        return h

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_hash"}


def format_contact_set(contacts):
    """Short stable text of a contact set, e.g. ``{ve:peg/v0|left/e2}``; ``free`` when empty."""
    if not contacts:
        return "free"
    return "{" + ", ".join(str(c) for c in sorted(contacts)) + "}"


def reduce_contacts(contacts, table):
    """The reduced contact set of formats.md: ee implies its end contacts, vv its incident ones.

    ``table`` is a FeatureTable (it knows the end vertices of edges and the edges at vertices).
    """
    kept = set(contacts)
    for c in [c for c in kept if c.kind == "ee"]:
        kept -= implied_contacts(c, table)
    for c in [c for c in kept if c.kind == "vv"]:
        kept -= implied_contacts(c, table)
    return frozenset(kept)


_IMPLIED = weakref.WeakKeyDictionary()  # FeatureTable -> {ee or vv Contact: the contacts it implies}


def implied_contacts(c, table):
    """The contacts an ee or vv contact implies (its end / incident ones), a set kept per table."""
    memo = _IMPLIED.get(table)
    if memo is None:
        memo = _IMPLIED[table] = {}
    hit = memo.get(c)
    if hit is None:
        hit = memo[c] = frozenset(_implied(c, table))
    return hit


def _implied(c, table):
    if c.kind == "ee":
        mv = table.moving_edge_vertices(c.moving)
        fv = table.fixed_edge_vertices(c.fixed)
        implied = {Contact("ve", v, c.fixed) for v in mv}
        implied |= {Contact("ev", c.moving, v) for v in fv}
        implied |= {Contact("vv", a, b) for a in mv for b in fv}
        return implied
    if c.kind == "vv":
        implied = {Contact("ve", c.moving, e) for e in table.fixed_vertex_edges(c.fixed)}
        implied |= {Contact("ev", e, c.fixed) for e in table.moving_vertex_edges(c.moving)}
        return implied
    return set()
