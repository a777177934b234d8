"""Analytic c-space obstacle features (after Brost, as cspace-math.md derives them).

``feature_for(table, contacts)`` returns the Feature of a reduced contact set: FreeSpace,
Facet (facet-ve / facet-ev), ThetaEdge (edge-class1..3, edge-vv), FixedThetaLine
(edge-class0, edge-parallel) or Vertex; it raises InfeasibleContactSet when the set
defines no feature. ``FeatureCache`` memoises it per contact set. A set with several
applicable branches (two theta* of a parallel pair) returns the best one with the others in
``feature.alternatives``; ``nearest_branch(feature, poses)`` picks the one the data lie on.
"""

from apo_contacts.contacts import format_contact_set
from apo_cspace.features.base import Feature, InfeasibleContactSet, nearest_branch
from apo_cspace.features.edges import FixedThetaLine, ThetaEdge
from apo_cspace.features.facets import Facet
from apo_cspace.features.factory import feature_for
from apo_cspace.features.free import FreeSpace
from apo_cspace.features.geometry import contact_geometry
from apo_cspace.features.vertex import Vertex

__all__ = [
    "Facet",
    "Feature",
    "FeatureCache",
    "FixedThetaLine",
    "FreeSpace",
    "InfeasibleContactSet",
    "ThetaEdge",
    "Vertex",
    "feature_for",
    "nearest_branch",
]


class FeatureCache:
    """Memoised feature_for for one FeatureTable; an infeasible set re-raises its error."""

    def __init__(self, table):
        self.table = table
        self._store = {}
        self._geometry = {}  # Contact -> ContactGeometry (or its InfeasibleContactSet)
        self.candidate_memo = {}  # select.py: detected pairs -> candidate contact sets
        self.reduce_memo = {}  # select.py: combination of pairs -> reduced set, or None
        self.steps_memo = {}  # segment.py: (state, state) -> one contact event or not

    def geometry(self, contact):
        """contact_geometry of one contact, computed once per cache (raises like it)."""
        hit = self._geometry.get(contact)
        if hit is None:
            try:
                hit = contact_geometry(self.table, contact)
            except InfeasibleContactSet as e:
                hit = e
            self._geometry[contact] = hit
        if isinstance(hit, InfeasibleContactSet):
            raise hit
        return hit

    def get(self, contacts, near=None):
        """The Feature of ``contacts`` (raises InfeasibleContactSet like feature_for).

        With ``near`` (poses (N, 3)) the branch nearest to them is returned (nearest_branch).
        """
        key = frozenset(contacts)
        hit = self._store.get(key)
        if hit is None:
            hit = self._infeasible_subset(key)
        if hit is None:
            try:
                hit = feature_for(self.table, key, self.geometry)
            except InfeasibleContactSet as e:
                hit = e
        self._store[key] = hit
        if isinstance(hit, InfeasibleContactSet):
            raise hit
        return hit if near is None else nearest_branch(hit, near)

    def _infeasible_subset(self, key):
        """The error of ``key`` if a subset one contact smaller is known to be infeasible, else None.

        Every configuration of a set satisfies each of its subsets' contacts, within each
        contact's validity range, so a subset with none leaves the set none either: the
        (costlier) feature of the larger set is not solved for.
        """
        for c in sorted(key):
            hit = self._store.get(key - {c})
            if isinstance(hit, InfeasibleContactSet):
                return InfeasibleContactSet(f"{format_contact_set(key)}: without {c} already: {hit}")
        return None

    def __len__(self):
        return len(self._store)
