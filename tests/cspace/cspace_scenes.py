"""Scene builders for the c-space tests (geometry of cspace-math.md 2.1; units are arbitrary there)."""

import hypothesis
import numpy as np

from apo_contacts.contacts import Contact
from apo_contacts.features import FeatureTable
from apo_contacts.scene import scene_from_json

PEG = [[-1, -2], [1, -2], [1, 2], [-1, 2]]  # v0 BL, v1 BR, v2 TR, v3 TL; e3 = left side (cw vertex TL)
RIGHT = [[1.2, -5], [10, -5], [10, 0], [1.2, 0]]  # v3 = b2, e2 = top (cw (10, 0)), e3 = hole wall (cw b2)
LEFT = [[-10, -5], [-1.2, -5], [-1.2, 0], [-10, 0]]  # v2 = b1, e1 = hole wall (cw (-1.2, -5))
L_SHAPE = np.array([[-1, -1], [10, -1], [10, 0], [0, 0], [0, 10], [-1, 10]], dtype=float)  # e2 floor, e3 wall


def make_table(moving, fixed, name="test"):
    """FeatureTable of a scene with moving polygon ``moving`` and fixed polygons {name: polygon}."""
    data = {
        "name": name,
        "moving": {"name": "peg", "polygon": np.asarray(moving, dtype=float).tolist()},
        "fixed": [{"name": k, "polygon": np.asarray(v, dtype=float).tolist()} for k, v in fixed.items()],
    }
    return FeatureTable(scene_from_json(data))


def assume(condition):
    """hypothesis.assume inside a property test; a plain check (AssertionError) elsewhere."""
    if hypothesis.currently_in_test_context():
        hypothesis.assume(condition)
    elif not condition:
        raise AssertionError("construction assumption failed")


def _rot(t):
    return np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])


def _ccw(tri):
    tri = np.asarray(tri)
    area = np.sum(tri[:, 0] * np.roll(tri[:, 1], -1) - np.roll(tri[:, 0], -1) * tri[:, 1])
    return tri if area > 0 else tri[::-1]


def star_polygon(rng, n):
    gaps = rng.uniform(1.0, 2.0, n)  # every angular gap >= 2 pi / (2 n): no near-collinear vertices
    ang = rng.uniform(0, 2 * np.pi) + np.cumsum(gaps) * (2 * np.pi / gaps.sum())
    r = rng.uniform(0.6, 1.4, n)
    return np.column_stack([r * np.cos(ang), r * np.sin(ang)]) + rng.uniform(-0.3, 0.3, 2)


def world_polygon(poly, q):
    return poly @ _rot(q[2]).T + q[:2]


def _in_cone(n_in, n_out, v):
    """Is direction v inside the (convex, < pi) cone from n_in counter-clockwise to n_out?"""
    cross = lambda a, b: a[0] * b[1] - a[1] * b[0]  # noqa: E731
    return cross(n_in, v) > 1e-3 and cross(v, n_out) > 1e-3


def build_contacts(rng, poly, q0, kinds):
    """Fixed triangles touching poly placed at q0; returns ({name: triangle}, [Contact]).

    Kinds: ve, ev, vv, ee, and "vw": a ve whose fixed edge is anti-parallel to the previous
    ve's (the other wall of a wedge, normals parallel).
    """
    n = len(poly)
    w = world_polygon(poly, q0)
    d = np.roll(w, -1, axis=0) - w
    d /= np.linalg.norm(d, axis=1)[:, None]
    normal = np.column_stack([d[:, 1], -d[:, 0]])  # outward, world
    cross = np.roll(d, 1, axis=0)[:, 0] * d[:, 1] - np.roll(d, 1, axis=0)[:, 1] * d[:, 0]
    convex = cross > 0
    used = rng.permutation(n)
    fixed, contacts = {}, []
    last_m = None
    for k, kind in enumerate(kinds):
        i = int(used[k % n])
        name = f"f{k}"
        size = rng.uniform(0.15, 0.3)
        if kind == "vw":  # the vertex whose normal cone holds the opposite direction
            assume(last_m is not None)
            hits = [j for j in range(n) if convex[j] and _in_cone(normal[j - 1], normal[j], -last_m)]
            assume(hits)
            i, m, kind = hits[0], -last_m, "ve"
        elif kind in ("ve", "vv"):
            assume(convex[i])
            lam = rng.uniform(0.15, 0.85)
            m = lam * normal[i - 1] + (1 - lam) * normal[i]  # inside the vertex's normal cone
            m /= np.linalg.norm(m)
        if kind in ("ve", "vv"):
            if kind == "ve":
                last_m = m
                e = np.array([m[1], -m[0]])  # fixed edge direction with outward normal -m
                s1, s2 = rng.uniform(0.05, 0.3, 2)
                tri = [w[i] - s1 * e, w[i] + s2 * e, w[i] + (s2 - s1) / 2 * e + size * m]
                fixed[name] = np.array(tri)
                contacts.append(Contact("ve", f"peg/v{i}", f"{name}/e0"))
            else:
                g = rng.uniform(0.2, 0.6)
                tri = [w[i], w[i] + size * _rot(-g) @ m, w[i] + size * _rot(g) @ m]
                fixed[name] = _ccw(tri)
                contacts.append(Contact("vv", f"peg/v{i}", f"{name}/v0"))
        else:
            length = np.linalg.norm(w[(i + 1) % n] - w[i])
            if kind == "ev":
                b = w[i] + rng.uniform(0.25, 0.75) * length * d[i]
                g = rng.uniform(0.3, 0.7)
                tilt = rng.uniform(-0.3, 0.3)
                tri = [b, b + size * _rot(tilt - g) @ normal[i], b + size * _rot(tilt + g) @ normal[i]]
                fixed[name] = _ccw(tri)
                contacts.append(Contact("ev", f"peg/e{i}", f"{name}/v0"))
            else:  # ee: fixed edge anti-parallel along the moving edge, overlapping part of it
                a0 = w[i] + rng.uniform(0.1, 0.5) * length * d[i]
                a1 = w[i] + rng.uniform(0.6, 1.3) * length * d[i]
                tri = [a1, a0, 0.5 * (a0 + a1) + size * normal[i]]
                fixed[name] = np.array(tri)
                contacts.append(Contact("ee", f"peg/e{i}", f"{name}/e0"))
    return fixed, contacts
