"""Executor settings: gantry limits, physics settings, tolerances (SI units, named fields).

Physics choice (../shared/notes/perf-anchors.md section 4, re-measured by ``apo bench
execution``): a 1 kHz step with 50 N / 2 N m motor caps keeps the worst transient
penetration near 0.01 mm at a 0.25 mm-per-side slot, far below the smallest clearance
(0.1 mm per side); at 240 Hz with 500 N it reaches 0.8 mm and parts tunnel. Collision
shapes are convex meshes with zero collision margin (pybullet's boxes round every edge
with a 1 mm margin, which fakes contact 0.4 mm early at a corner).
"""

import math
from dataclasses import dataclass, field, replace

import numpy as np


@dataclass(frozen=True)
class GantryLimits:
    """Joint limits of the x-y-theta gantry (m, rad) and its velocity/acceleration limits."""

    lower: tuple = (-0.3, -0.3, -math.pi)
    upper: tuple = (0.3, 0.3, math.pi)
    max_velocity: tuple = (0.05, 0.05, 0.5)  # m/s, m/s, rad/s
    max_acceleration: tuple = (0.5, 0.5, 5.0)  # m/s^2, m/s^2, rad/s^2
    max_force: tuple = (50.0, 50.0, 2.0)  # N, N, N m (motor caps)

    def arrays(self):
        return {k: np.asarray(getattr(self, k), dtype=float) for k in
                ("lower", "upper", "max_velocity", "max_acceleration", "max_force")}


@dataclass(frozen=True)
class SimSettings:
    """Physics settings of the pybullet world."""

    time_step_s: float = 1e-3
    solver_iterations: int = 50
    friction: float = 0.5
    collision_margin_m: float = 0.0
    # speculative contacts only this close: Bullet otherwise treats a corner passing a corner
    # 0.02 mm away as an impact along the diagonal and shoves the peg onto the wall top
    contact_threshold_m: float = 1e-5
    # cached contact points are dropped after this much drift (Bullet's default 0.02 m keeps a
    # stale point of a wall's top face alive while the peg slides past its edge: fake sticking)
    contact_breaking_m: float = 1e-5
    link_mass_kg: float = 0.5
    link_inertia_kg_m2: float = 1e-4
    position_gain: float = 0.1  # pybullet POSITION_CONTROL gains, in [0, 1]
    velocity_gain: float = 1.0
    peg_z_gap_m: float = 0.001  # the peg floats this far above the table and below the top
    peg_mass_kg: float = 0.05
    grip_force_n: float = 5000.0  # max force of the weld between wrist and peg (rigid grip)
    grip_erp: float = 0.2  # error reduction of the weld per step (pybullet's default 0.2)


@dataclass(frozen=True)
class Tolerances:
    """Validation and success tolerances."""

    goal_position_m: float = 5e-4
    goal_theta_rad: float = 0.01
    max_penetration_m: float = 5e-5  # validation: deepest allowed overlap of a path sample
    max_step_m: float = 0.02  # validation: largest gap between consecutive path samples
    max_step_rad: float = 0.35
    check_step_m: float = 2.5e-4  # penetration is checked along each interval at this spacing
    segment_gap_m: float = 1e-5  # validation: |end[k] - start[k+1]| (position, rho-weighted)
    jam_error_m: float = 1e-3  # tracking error that counts as stuck ...
    jam_theta_rad: float = 0.03
    jam_time_s: float = 0.3  # ... when it lasts this long
    settle_s: float = 0.3  # hold time after the trajectory ends


@dataclass(frozen=True)
class HybridSettings:
    """Force-reference mode: small force along each contact normal, impedance elsewhere."""

    normal_force_n: float = 0.5
    stiffness_n_m: float = 50000.0  # tangent (and free-space) stiffness
    normal_stiffness_n_m: float = 10000.0  # weaker spring along the contact normals (drift 0.05 mm)
    damping_ratio: float = 1.0
    extent_margin_m: float = 0.0  # a contact pushes only where its features overlap
    # the command follows each contact along its normal until the sensed force there is the
    # reference (a displaced wall is followed, not hit): speed per newton of force error
    follow_m_s_n: float = 0.0  # off: at 0.004 three of five bundled demos drift 1.7 mm and jam in their own world
    max_follow_m: float = 3e-3  # the following never moves the command farther than this
    max_seek_m: float = 1e-4  # nor seeks a contact not felt farther past its modeled place
    # the wrist turns toward the angle between the sensed and the modeled normal of a felt
    # contact on a fixed edge (a turned fixture), this fraction per sensor reading, at most
    align_gain: float = 0.2
    max_align_rad: float = math.radians(2.0)


@dataclass(frozen=True)
class MonitorSettings:
    """Execution monitoring: the sensed contact state against the model's, and what to do.

    A sensed point presses harder than ``touch_force_n`` to count; it belongs to an expected
    contact on the same part whose normal is within ``normal_match_deg``. An expected contact
    felt more than ``gap_tol_m`` before its predicted place moves the executor's estimate of
    the world's offset (localize); one still not felt ``gap_tol_m`` past it, or an unexpected
    contact lasting ``grace_s``, starts a recovery (trajectory paused) that may travel
    ``max_search_m`` at ``seek_speed_m_s``; past that, or past ``force_limit_n`` for
    ``force_limit_s``, the run stops.
    """

    enabled: bool = False
    sense_period_s: float = 0.003  # the contact sensors are read (and the monitor runs) this often
    touch_force_n: float = 0.05
    normal_match_deg: float = 30.0
    gap_tol_m: float = 2e-4
    grace_s: float = 0.003  # (at least one sensor reading)
    force_limit_n: float = 20.0
    force_limit_s: float = 0.05
    seek_speed_m_s: float = 0.004
    max_search_m: float = 3e-3
    press_force_n: float = 0.5  # a slide off an unexpected contact keeps pressing this hard ...
    clear_s: float = 0.03  # ... and ends when the contact stays gone this long with the part
    drop_m: float = 5e-5  # this far past the face (a corner dropped off it)
    admittance_m_s_n: float = 0.002  # command speed per newton of force error in a slide
    max_recoveries: int = 8
    guard_m: float = 2e-3  # within this of a contact's surface (this segment's or the next) ...
    guard_speed_m_s: float = 0.004  # ... the path runs at most this fast (guarded approach)


@dataclass(frozen=True)
class ExecConfig:
    """Everything the executor needs besides the scene and the path."""

    limits: GantryLimits = field(default_factory=GantryLimits)
    sim: SimSettings = field(default_factory=SimSettings)
    tol: Tolerances = field(default_factory=Tolerances)
    hybrid: HybridSettings = field(default_factory=HybridSettings)
    monitor: MonitorSettings = field(default_factory=MonitorSettings)
    mode: str = "position"  # or "hybrid"
    contact_standoff_m: float = 2e-5  # command samples in contact this far off the modeled surface
    speed_scale: float = 1.0  # fraction of the velocity limits the time parametrisation uses
    record_rate_hz: float = 50.0
    max_duration_s: float = 600.0  # validation: a longer trajectory is refused (simulated seconds)
    allow_partial: bool = False  # validation: run a model that covers part of its demonstration

    def with_(self, **kw):
        return replace(self, **kw)
