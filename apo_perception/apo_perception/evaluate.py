"""Tracker accuracy against a bag's ground truth: planar errors, trusted share, stage times."""

from dataclasses import dataclass

import numpy as np

from apo_perception.track import planar_truth


@dataclass(frozen=True)
class Accuracy:
    """Planar pose errors of the trusted frames [m, rad] and counts."""

    frames: int
    trusted: int
    pos_err: np.ndarray  # (K,) position error norms [m]
    theta_err: np.ndarray  # (K,) |theta error| [rad]

    def summary(self):
        """dict of medians and 95th percentiles in mm / deg."""
        if not len(self.pos_err):
            return {"frames": self.frames, "trusted": 0}
        return {
            "frames": self.frames,
            "trusted": self.trusted,
            "pos_median_mm": 1e3 * float(np.median(self.pos_err)),
            "pos_p95_mm": 1e3 * float(np.percentile(self.pos_err, 95)),
            "theta_median_deg": float(np.degrees(np.median(self.theta_err))),
            "theta_p95_deg": float(np.degrees(np.percentile(self.theta_err, 95))),
        }


def accuracy(results, bag):
    """Errors of the trusted frames' planar poses against ``ground_truth/<moving>/pose``."""
    trusted = [r for r in results if r.trusted]
    if not results:
        return Accuracy(0, 0, np.zeros(0), np.zeros(0))
    truth = planar_truth(bag, results[0].moving, [r.t for r in trusted])
    est = np.array([r.planar for r in trusted]).reshape(-1, 3)
    ok = np.all(np.isfinite(truth), axis=1)
    d = est[ok] - truth[ok]
    dtheta = np.abs((d[:, 2] + np.pi) % (2 * np.pi) - np.pi)
    return Accuracy(len(results), len(trusted), np.hypot(d[:, 0], d[:, 1]), dtheta)


def stage_medians(results):
    """Median per-stage time [ms] over frames, and the median total."""
    keys = sorted({k for r in results for k in r.stage_ms})
    out = {k: float(np.median([r.stage_ms.get(k, 0.0) for r in results])) for k in keys}
    out["total"] = float(np.median([sum(r.stage_ms.values()) for r in results]))
    return out
