"""Checks of the messages a stereo bag's topics carry: each topic its type, each image whole.

A bag is input like any file: a topic with another type, bytes that do not decode, or an
image whose size fields disagree with its data is an InputError naming the bag and the
topic, never an AttributeError deep in the tracker.
"""

import numpy as np

from apo_contacts.errors import InputError

ENCODINGS = {"mono8": 1, "rgb8": 3, "bgr8": 3}
MAX_SIDE_PX = 16384


def decode(ts, raw, type_name, wanted, source, topic):
    """The message of ``raw`` (rosbags typestore ``ts``) when ``type_name`` is ``wanted``."""
    if type_name != wanted:
        raise InputError(source, topic, f"carries {type_name}, not {wanted}")
    try:
        return ts.deserialize_cdr(raw, type_name)
    except Exception as e:  # noqa: BLE001 - rosbags raises assorted errors on bad bytes
        raise InputError(source, topic, f"a {wanted} message does not decode ({type(e).__name__})") from None


def image_array(msg, source, topic):
    """Grey image (h, w) uint8 of a sensor_msgs/Image in mono8, rgb8 or bgr8, checked."""
    enc = msg.encoding
    if enc not in ENCODINGS:
        raise InputError(source, topic, f"image encoding {enc[:20]!r} is not supported (mono8, rgb8, bgr8)")
    h, w, step, ch = int(msg.height), int(msg.width), int(msg.step), ENCODINGS[enc]
    if not (0 < h <= MAX_SIDE_PX and 0 < w <= MAX_SIDE_PX):
        raise InputError(source, topic, f"image size {w} x {h} is not a camera image")
    if step < ch * w or len(msg.data) != h * step:
        raise InputError(source, topic, f"image data ({len(msg.data)} bytes) does not match "
                                        f"{h} rows of step {step} for {w} px {enc}")
    rows = np.asarray(msg.data, np.uint8).reshape(h, step)
    if ch == 1:
        return rows[:, :w]
    rgb = rows[:, : 3 * w].reshape(h, w, 3)
    weights = (0.299, 0.587, 0.114) if enc == "rgb8" else (0.114, 0.587, 0.299)
    return np.clip(rgb @ np.array(weights), 0, 255).astype(np.uint8)


def camera_info(fields, source, topic, right=False):
    """The CameraInfo field dict (``bagio.info_fields``) if the rig can be built from it:
    a positive size, a 3x4 projection with finite, positive focal lengths, and for the
    right camera a baseline term (P[0, 3] < 0: the right camera sits at +x of the left)."""
    w, h = int(fields["width"]), int(fields["height"])
    if not (0 < w <= MAX_SIDE_PX and 0 < h <= MAX_SIDE_PX):
        raise InputError(source, topic, f"camera size {w} x {h} is not a camera's")
    p = np.asarray(fields["p"], float)
    if p.shape != (12,) or not np.all(np.isfinite(p)):
        raise InputError(source, topic, "projection p must be 12 finite numbers")
    fx, fy = p[0], p[5]
    if not (fx > 0 and fy > 0):
        raise InputError(source, topic, f"focal lengths fx = {fx:g}, fy = {fy:g} px must be positive")
    if right and not p[3] < 0:
        raise InputError(source, topic, f"p[3] = {p[3]:g} gives no stereo baseline (must be -fx * baseline < 0)")
    return fields
