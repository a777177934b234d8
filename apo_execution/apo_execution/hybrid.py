"""Force-reference control (the paper's force references): a small force along each c-surface
normal of the segment's contact set (where its features overlap), stiff impedance along the
tangent directions, on the translational axes; the wrist angle stays position-controlled.
Only contact segments use it: in free space there is no normal to press along, and the
executor position-controls all axes there (the impedance law overshot a free approach that
runs microns inside a wall's line by 12 um and caught the peg's corner on the wall's top).

Force f = k P_t e + k_n P_n e + D de - F sum_r n_r over (x, y), with n_r the xy parts of the
contact normals (signed-distance gradients, > 0 outside), P_n the projector onto their span
and P_t = I - P_n. The weaker normal spring k_n bounds the drift where a modeled contact is
not there (F / k_n).

Following (``follow``): the sensors report the force on each expected contact; the command
moves along that contact's normal toward it while the force is below the reference and away
while it is above, so in a world displaced from the model's the contact is made and kept at
about the reference force (an admittance loop around the force reference).
"""

import numpy as np

from apo_execution.contact_geom import normals as contact_normals

FOLLOW_FORCE_CLIP_N = 2.0  # force errors beyond this move the command no faster


class HybridController:
    """Computes the x, y forces of the force-reference mode for one scene."""

    def __init__(self, table, settings, masses):
        self.table, self.s = table, settings
        self.k = settings.stiffness_n_m
        self.kn = settings.normal_stiffness_n_m
        self.d = 2 * settings.damping_ratio * np.sqrt(self.k * np.asarray(masses[:2]))

    def normals(self, contacts, q_ref):
        """xy normals (R, 2) of the contacts that are geometrically there at q_ref."""
        if not contacts:
            return np.zeros((0, 2))
        return contact_normals(self.table, contacts, q_ref, self.s.extent_margin_m)[:, :2]

    def force(self, contacts, q_ref, qd_ref, q, qd, q_model=None):
        """x, y forces toward the command q_ref; the normals are those at ``q_model`` (the
        reference in the model's scene, before any following offset; default q_ref)."""
        e, de = (q_ref - q)[:2], (qd_ref - qd)[:2]
        n = self.normals(contacts, q_ref if q_model is None else q_model)
        f = self.d * de
        if len(n) == 0:
            return f + self.k * e
        pn = n.T @ np.linalg.pinv(n @ n.T) @ n  # (2, 2) projector onto the normals' span
        en = pn @ e
        return f + self.k * (e - en) + self.kn * en - self.s.normal_force_n * n.sum(axis=0)

    def follow(self, expected, felt, dt):
        """Command offset increment (2,) [m] over dt: along each expected contact's normal,
        ``follow_m_s_n`` x (felt - reference force); ``expected`` from sensing.expected_contacts.
        A contact not felt is sought only until the part is ``max_seek_m`` past its modeled place."""
        step = np.zeros(2)
        for e, f in zip(expected, felt, strict=True):
            err = min(max(f - self.s.normal_force_n, -FOLLOW_FORCE_CLIP_N), FOLLOW_FORCE_CLIP_N)
            if err < 0 and e.gap < -self.s.max_seek_m:
                continue  # not felt this far past its modeled place: no further (the monitor's case)
            step += e.normal * (self.s.follow_m_s_n * err * dt)
        return step
