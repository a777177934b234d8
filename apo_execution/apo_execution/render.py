"""Pictures of an execution: TinyRenderer frames and a Fig. 15-like filmstrip PNG."""


import numpy as np
import pybullet

CAMERA_DISTANCE_M = 0.28
CAMERA_PITCH_DEG = -60.0
CAMERA_YAW_DEG = 0.0


def render_rgb(sim, width=320, height=240):
    """RGB (h, w, 3) uint8 of sim, looking at the fixed parts' centre from above."""
    pts = np.vstack([b.polygon for b in sim.scene.fixed])
    centre = [float(pts[:, 0].mean()), float(0.5 * (pts[:, 1].min() + pts[:, 1].max())), 0.0]
    view = sim.bc.computeViewMatrixFromYawPitchRoll(centre, CAMERA_DISTANCE_M, CAMERA_YAW_DEG,
                                                    CAMERA_PITCH_DEG, 0.0, 2)
    proj = sim.bc.computeProjectionMatrixFOV(45.0, width / height, 0.01, 2.0)
    _, _, rgba, _, _ = sim.bc.getCameraImage(width, height, view, proj, renderer=pybullet.ER_TINY_RENDERER,
                                             flags=pybullet.ER_NO_SEGMENTATION_MASK)
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]


def frame_captions(frames, events, per_frame=3):
    """Caption lines per frame: the monitor events since the previous frame (time, deviation,
    action; at most ``per_frame``, then a count of the rest)."""
    out, prev = [], -float("inf")
    for t, _ in frames:
        mine = [e for e in events or () if prev < e["time"] <= t]
        lines = [f"{e['time']:.2f} s {e['deviation'][:34]}: {e['action'].split(':')[0]}" for e in mine[:per_frame]]
        if len(mine) > per_frame:
            lines.append(f"+{len(mine) - per_frame} more events")
        out.append(lines)
        prev = t
    return out


def write_filmstrip(frames, path, title="", events=None):
    """Write frames [(t, rgb)] side by side as one PNG (atomic); returns the path.

    ``events``: the monitor's events (the result's ``monitor`` list), written under the frame
    each happened before."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(frames)
    captions = frame_captions(frames, events)
    rows = max((len(c) for c in captions), default=0)
    fig, axes = plt.subplots(1, n, figsize=(2.4 * n, 2.2 + 0.3 * rows), squeeze=False)
    for ax, (t, img), lines in zip(axes[0], frames, captions, strict=True):
        ax.imshow(img)
        ax.set_title(f"t = {t:.2f} s", fontsize=8)
        ax.axis("off")
        if lines:
            ax.text(0.0, -0.04, "\n".join(lines), transform=ax.transAxes, fontsize=5.5, va="top",
                    color="#b00000", wrap=True)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    from apo_contacts.outputs import atomic_write

    try:
        atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=100), binary=True)
    finally:
        plt.close(fig)
    return path
