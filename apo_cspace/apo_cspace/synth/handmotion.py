"""Commanded hand trajectories: a start pose and legs to target poses, each with a time profile.

Profiles: ``minjerk`` (from rest to rest, the smooth reach of a person), ``creep`` (a guarded
approach: an eased start, then a slow constant speed, so the last millimetres before a
surface take many frames) and ``hold`` (a pause at the leg's start). Targets may lie inside
fixed parts: the hand then presses the part onto them (``contactsim``). A slow smooth tremor
can be added on top. Nothing here knows the scene.
"""

from dataclasses import dataclass, field

import numpy as np

PROFILES = ("minjerk", "creep", "hold")
CREEP_EASE = 0.15  # fraction of a creep leg spent accelerating


@dataclass(frozen=True)
class HandLeg:
    target: np.ndarray  # (3,) commanded pose at the leg's end (x [m], y [m], theta [rad])
    duration: float  # s
    profile: str = "minjerk"
    name: str = ""


def _progress(tau, profile):
    tau = np.clip(tau, 0.0, 1.0)
    if profile == "minjerk":
        return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    if profile == "creep":
        a = CREEP_EASE
        return np.where(tau < a, tau**2 / (2 * a), tau - a / 2) / (1 - a / 2)
    return np.zeros_like(tau)


@dataclass
class HandPath:
    """A commanded trajectory: ``start`` then ``legs`` in order; ``name`` says what it shows."""

    name: str
    start: np.ndarray
    legs: list = field(default_factory=list)
    tremor: tuple = ()  # ((amplitude (3,), frequency Hz (3,), phase (3,)), ...) summed sinusoids

    def add(self, target, duration, profile="minjerk", name=""):
        """Append a leg to ``target`` (a hold keeps the previous target); returns self."""
        if profile not in PROFILES:
            raise ValueError(f"unknown profile {profile!r}")
        if not duration > 0:
            raise ValueError("a leg's duration must be positive")
        prev = self.end
        tgt = prev.copy() if profile == "hold" else np.asarray(target, float)
        self.legs.append(HandLeg(tgt, float(duration), profile, name))
        return self

    def mirrored(self):
        """The same motion reflected in the plane x = 0: (x, y, theta) -> (-x, y, -theta)."""
        m = np.array([-1.0, 1.0, -1.0])
        legs = [HandLeg(leg.target * m, leg.duration, leg.profile, leg.name) for leg in self.legs]
        tremor = tuple((amp, freq, phase + np.array([np.pi, 0.0, np.pi])) for amp, freq, phase in self.tremor)
        return HandPath(self.name, self.start * m, legs, tremor)

    @property
    def end(self):
        return np.asarray(self.legs[-1].target if self.legs else self.start, float).copy()

    @property
    def duration(self):
        return float(sum(leg.duration for leg in self.legs))

    def boundaries(self):
        return np.concatenate([[0.0], np.cumsum([leg.duration for leg in self.legs])])

    def sample(self, t):
        """Commanded poses (N, 3) at times t (s), tremor included."""
        t = np.asarray(t, float)
        bounds = self.boundaries()
        out = np.empty((len(t), 3))
        k = np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, len(self.legs) - 1)
        starts = np.array([self.start] + [leg.target for leg in self.legs[:-1]], float)
        targets = np.array([leg.target for leg in self.legs], float)
        for i, leg in enumerate(self.legs):
            sel = k == i
            if sel.any():
                s = _progress((t[sel] - bounds[i]) / leg.duration, leg.profile)
                out[sel] = starts[i] + s[:, None] * (targets[i] - starts[i])
        for amp, freq, phase in self.tremor:
            out += np.asarray(amp) * np.sin(2 * np.pi * np.asarray(freq) * t[:, None] + np.asarray(phase))
        return out

    def fine_times(self, step_m, rho, dt_max=0.02):
        """Times at which the commanded pose moves at most ``step_m`` (metric x, y, rho theta)
        between neighbours, and at most ``dt_max`` s apart."""
        total = self.duration
        t = np.linspace(0.0, total, max(2, int(np.ceil(total / (dt_max / 8))) + 1))
        q = self.sample(t)
        w = np.array([1.0, 1.0, rho])
        ds = np.sqrt(np.sum((np.diff(q, axis=0) * w) ** 2, axis=1))
        s = np.concatenate([[0.0], np.cumsum(ds)])
        n = max(int(np.ceil(s[-1] / step_m)), int(np.ceil(total / dt_max))) + 1
        by_length = np.interp(np.linspace(0.0, s[-1], n), s, t)
        return np.unique(np.concatenate([by_length, np.linspace(0.0, total, int(np.ceil(total / dt_max)) + 1)]))
