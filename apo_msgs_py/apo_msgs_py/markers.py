"""visualization_msgs/MarkerArray views of contacts and of the model (for RViz / Foxglove).

Frame ``world``; the plane z = 0. Namespaces: ``fixed`` (fixed bodies), ``part`` (the moving
outline at a pose), ``contacts`` (one sphere per contact), ``path`` (modeled path, line strip),
``transitions`` (segment end configurations), ``labels`` (segment contact sets as text).
"""

import numpy as np

from apo_msgs_py.convert import stamp_to_msg
from apo_msgs_py.topics import WORLD_FRAME

LINE_WIDTH_M = 0.0005
SPHERE_M = 0.002
TEXT_M = 0.004


def _marker(ns, mid, kind, stamp, rgba, scale):
    from visualization_msgs.msg import Marker

    m = Marker()
    m.header.frame_id = WORLD_FRAME
    m.header.stamp = stamp_to_msg(stamp)
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = scale
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    return m


def _points(xy, closed=True):
    from geometry_msgs.msg import Point

    pts = [Point(x=float(x), y=float(y), z=0.0) for x, y in np.asarray(xy, float)]
    return pts + pts[:1] if closed and pts else pts


def _world(polygon, pose):
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    p = np.asarray(polygon, float)
    return np.c_[c * p[:, 0] - s * p[:, 1] + x, s * p[:, 0] + c * p[:, 1] + y]


def _feature_point(scene, name, pose):
    """World point marking a feature: a vertex itself, an edge's midpoint."""
    obj, feat = name.split("/")
    body = scene.moving if obj == scene.moving.name else scene.fixed_body(obj)
    poly = np.asarray(body.polygon, float)
    if obj == scene.moving.name:
        poly = _world(poly, pose)
    i = int(feat[1:])
    return poly[i] if feat[0] == "v" else 0.5 * (poly[i] + poly[(i + 1) % len(poly)])


def fixed_markers(scene, stamp, first_id=0):
    from visualization_msgs.msg import Marker

    out = []
    for k, body in enumerate(scene.fixed):
        m = _marker("fixed", first_id + k, Marker.LINE_STRIP, stamp, (0.6, 0.6, 0.6, 1.0), LINE_WIDTH_M)
        m.points = _points(body.polygon)
        out.append(m)
    return out


def contacts_markers(scene, stamp, pose, contacts):
    """MarkerArray of the part at ``pose`` and a sphere at each contact (moving feature side)."""
    from visualization_msgs.msg import Marker, MarkerArray

    part = _marker("part", 0, Marker.LINE_STRIP, stamp, (0.1, 0.4, 0.9, 1.0), LINE_WIDTH_M)
    part.points = _points(_world(scene.moving.polygon, pose))
    spheres = _marker("contacts", 0, Marker.SPHERE_LIST, stamp, (0.9, 0.2, 0.1, 1.0), SPHERE_M)
    pts = []
    for c in sorted(contacts):
        side = c.fixed if c.kind == "ev" else c.moving
        pts.append(_feature_point(scene, side, pose))
    spheres.points = _points(pts, closed=False)
    if not pts:
        spheres.action = Marker.DELETE
    return MarkerArray(markers=[part, spheres])


def model_markers(scene, stamp, model_json):
    """MarkerArray of a model (formats.md dict): fixed bodies, path, transitions, segment labels."""
    from visualization_msgs.msg import Marker, MarkerArray

    from apo_contacts.contacts import Contact, format_contact_set

    out = [Marker(action=Marker.DELETEALL)] + fixed_markers(scene, stamp)
    path = np.asarray(model_json["path"], float).reshape(-1, 4)
    line = _marker("path", 0, Marker.LINE_STRIP, stamp, (0.1, 0.7, 0.2, 1.0), LINE_WIDTH_M)
    line.points = _points(path[:, 1:3], closed=False)
    out.append(line)
    ends = _marker("transitions", 0, Marker.SPHERE_LIST, stamp, (0.9, 0.6, 0.0, 1.0), SPHERE_M)
    ends.points = _points([s["end"][:2] for s in model_json["segments"][:-1]], closed=False)
    out.append(ends)
    for k, seg in enumerate(model_json["segments"]):
        text = _marker("labels", k, Marker.TEXT_VIEW_FACING, stamp, (1.0, 1.0, 1.0, 1.0), TEXT_M)
        mid = 0.5 * (np.asarray(seg["start"][:2]) + np.asarray(seg["end"][:2]))
        text.pose.position.x, text.pose.position.y = float(mid[0]), float(mid[1])
        text.text = f"s{k} {format_contact_set(frozenset(Contact.from_json(c) for c in seg['contacts']))}"
        out.append(text)
    return MarkerArray(markers=out)
