"""Pictures of a model like the paper's Figure 13 (path in c-space) and 14 (part in the scene)."""

import os

import numpy as np

from apo_cspace.io import atomic_write

COLORS = ["#7f7f7f", "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _segment_label(k, seg):
    kinds = "+".join(c["kind"] for c in seg["contacts"]) or "free"
    return f"s{k} {kinds} ({seg['feature']})"


def _save(fig, path):
    plt = _plt()
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110), binary=True)
    plt.close(fig)


def plot_cspace(model, observed, path_png):
    """Figure 13: the modeled path in (x, y, theta), segments coloured, raw observations as dots."""
    plt = _plt()
    fig = plt.figure(figsize=(12, 5.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    path = np.asarray(model["path"])
    seg_of_obs = np.array([o["segment"] for o in model["observations"]])
    obs = np.asarray(observed)
    for k, seg in enumerate(model["segments"]):
        c = COLORS[k % len(COLORS)]
        sel = (path[:, 0] >= seg["t_start"]) & (path[:, 0] <= seg["t_end"])
        p = path[sel]
        ax.plot(p[:, 1] * 1e3, p[:, 2] * 1e3, np.degrees(p[:, 3]), color=c, lw=2.2, label=_segment_label(k, seg))
        o = obs[seg_of_obs == k]
        ax.scatter(o[:, 0] * 1e3, o[:, 1] * 1e3, np.degrees(o[:, 2]), color=c, s=8, alpha=0.5)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("theta (deg)")
    ax.set_title("path in c-space (dots: observations)")
    ax.legend(fontsize=7, loc="upper left")
    t_obs = np.array([o["t"] for o in model["observations"]])
    p_state = [o.get("p_state") for o in model["observations"]]
    rows = 4 if all(p is not None for p in p_state) else 3
    for j, (name, scale) in enumerate([("x (mm)", 1e3), ("y (mm)", 1e3), ("theta (deg)", None)]):
        axj = fig.add_subplot(rows, 2, 2 * (j + 1))
        for k, seg in enumerate(model["segments"]):
            c = COLORS[k % len(COLORS)]
            sel = (path[:, 0] >= seg["t_start"]) & (path[:, 0] <= seg["t_end"])
            yv = path[sel, 1 + j]
            axj.plot(path[sel, 0], np.degrees(yv) if scale is None else yv * scale, color=c, lw=1.8)
            m = seg_of_obs == k
            ov = obs[m, j]
            axj.scatter(t_obs[m], np.degrees(ov) if scale is None else ov * scale, color=c, s=6, alpha=0.5)
        axj.set_ylabel(name, fontsize=8)
        axj.tick_params(labelsize=7)
    if rows == 4:
        _plot_p_state(fig.add_subplot(rows, 2, 8), model, t_obs, seg_of_obs, np.array(p_state, dtype=float))
    fig.axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    _save(fig, path_png)


def _plot_p_state(ax, model, t_obs, seg_of_obs, p_state):
    """The strip under Figure 13: each observation's probability that its segment's contact set
    is the true one (bars coloured by segment), and each segment's confidence (a black line)."""
    width = np.median(np.diff(t_obs)) if len(t_obs) > 1 else 1.0
    colors = [COLORS[k % len(COLORS)] for k in seg_of_obs]
    ax.bar(t_obs, p_state, width=width, color=colors, align="center", linewidth=0)
    for seg in model["segments"]:
        if seg.get("confidence") is not None:
            ax.hlines(seg["confidence"], seg["t_start"], seg["t_end"], color="k", lw=1.2)
    ax.set_ylim(0.0, 1.02)
    ax.set_ylabel("p(state)", fontsize=8)
    ax.tick_params(labelsize=7)


def plot_scene(scene, model, path_png, samples=24, zoom=None):
    """Figure 14: the part drawn at path samples in the scene (colour = segment)."""
    plt = _plt()
    from matplotlib.patches import Polygon as Patch

    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    path = np.asarray(model["path"])
    body = np.asarray(scene.moving.polygon)
    idx = np.unique(np.linspace(0, len(path) - 1, samples).round().astype(int))
    for ax, title in zip(axes, ["whole motion", "contact region"], strict=True):
        for b in scene.fixed:
            ax.add_patch(Patch(np.asarray(b.polygon), closed=True, fc="#d9d9d9", ec="k", lw=0.8))
        for i in idx:
            t, x, y, th = path[i]
            k = _segment_at(model, t)
            c, s = np.cos(th), np.sin(th)
            pts = body @ np.array([[c, s], [-s, c]]) + [x, y]
            ax.add_patch(Patch(pts, closed=True, fill=False, ec=COLORS[k % len(COLORS)], lw=1.0))
        ax.plot(path[:, 1], path[:, 2], "k-", lw=0.6, alpha=0.6)
        ax.set_aspect("equal")
        ax.set_title(title)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    allpts = np.concatenate([np.asarray(b.polygon) for b in scene.fixed] + [path[:, 1:3]])
    pad = 0.1 * (allpts.max(0) - allpts.min(0)).max()
    axes[0].set_xlim(allpts[:, 0].min() - pad, allpts[:, 0].max() + pad)
    axes[0].set_ylim(allpts[:, 1].min() - pad, allpts[:, 1].max() + pad)
    contact_t = [s for s in model["segments"] if s["contacts"]]
    if contact_t:
        sel = path[(path[:, 0] >= contact_t[0]["t_start"])]
        r = float(np.max(np.hypot(body[:, 0], body[:, 1])))
        lo, hi = sel[:, 1:3].min(0) - r, sel[:, 1:3].max(0) + r
        axes[1].set_xlim(lo[0], hi[0])
        axes[1].set_ylim(lo[1], hi[1])
    handles = [plt.Line2D([], [], color=COLORS[k % len(COLORS)], label=_segment_label(k, s)) for k, s in enumerate(model["segments"])]
    axes[1].legend(handles=handles, fontsize=7, loc="best")
    fig.tight_layout()
    _save(fig, path_png)


def _segment_at(model, t):
    for k, s in enumerate(model["segments"]):
        if t <= s["t_end"]:
            return k
    return len(model["segments"]) - 1


def plot_model(scene, model, observed, out_dir, stem="model"):
    """Write both figures into out_dir; returns their paths."""
    a = os.path.join(out_dir, f"{stem}_cspace.png")
    b = os.path.join(out_dir, f"{stem}_scene.png")
    plot_cspace(model, observed, a)
    plot_scene(scene, model, b)
    return [a, b]
