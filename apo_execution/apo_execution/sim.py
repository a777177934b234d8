"""The pybullet world: a table, the scene's fixed parts as prisms, and an x-y-theta gantry.

One ``BulletClient(DIRECT)`` per ``GantrySim``, fixed time step, stepped by count. z is up
(REP-103), the table top is the plane z = 0, gravity (0, 0, -9.81). The gantry's joints
are ``gantry_x`` (prismatic along world x), ``gantry_y`` (prismatic along y) and
``gantry_theta`` (revolute about z); its wrist frame is the peg's body frame, so joint
positions are the peg pose (x, y, theta). The gripper holds the peg rigidly (one link).
"""

import contextlib
import os

import numpy as np


@contextlib.contextmanager
def _quiet_fds():
    """Silence C-level prints (pybullet's build-time banner and "argv[0]=") on fds 1 and 2."""
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in (1, 2):
            os.dup2(null, fd)
        yield
    finally:
        for fd, s in zip((1, 2), saved, strict=True):
            os.dup2(s, fd)
            os.close(s)
        os.close(null)


with _quiet_fds():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

from apo_contacts.polygons import convex_pieces  # noqa: E402
from apo_execution.config import GantryLimits, SimSettings  # noqa: E402

JOINT_NAMES = ("gantry_x", "gantry_y", "gantry_theta")
GRAVITY = (0.0, 0.0, -9.81)
TABLE_HALF = (0.5, 0.5, 0.01)  # visual table slab below z = 0 (m)
PEG_COLOR = (0.85, 0.45, 0.1, 1.0)
FIXED_COLOR = (0.55, 0.6, 0.7, 1.0)


class GantrySim:
    """A fresh pybullet world for one scene; ``step()`` advances one fixed time step."""

    def __init__(self, scene, limits=None, settings=None, start=(0.0, 0.0, 0.0), grasp_rad=0.0):
        """``scene``: the world to simulate; ``grasp_rad``: the part held turned by this much
        about its body origin (joint positions then differ from the part's pose in theta)."""
        limits, settings = limits or GantryLimits(), settings or SimSettings()
        self.scene, self.limits, self.settings = scene, limits, settings
        self.grasp_rad = float(grasp_rad)
        self._lim = limits.arrays()
        import sys

        sys.stdout.flush()
        with _quiet_fds():
            self.bc = BulletClient(connection_mode=pybullet.DIRECT)
        bc = self.bc
        bc.setGravity(*GRAVITY)
        bc.setPhysicsEngineParameter(fixedTimeStep=settings.time_step_s,
                                     numSolverIterations=settings.solver_iterations, numSubSteps=0,
                                     contactBreakingThreshold=settings.contact_breaking_m)
        self.dt = settings.time_step_s
        self.time = 0.0
        self._table()
        self.fixed_ids = [self._prism_body(b.polygon, 0.0, scene.thickness, FIXED_COLOR) for b in scene.fixed]  # list per part
        self.fixed_names = [b.name for b in scene.fixed]
        self.owner = {i: b for ids, b in zip(self.fixed_ids, self.fixed_names, strict=True) for i in ids}
        self.cid = bc._client
        self.gantry = self._gantry()
        self.joints = [0, 1, 2]
        for j, q in zip(self.joints, start, strict=True):
            bc.resetJointState(self.gantry, j, float(q), 0.0)
        self.peg_ids, self.peg_centres = self._peg(start)
        self.hold(start)

    # --- construction -------------------------------------------------------------------
    def _table(self):
        bc = self.bc
        vis = bc.createVisualShape(pybullet.GEOM_BOX, halfExtents=TABLE_HALF, rgbaColor=(0.92, 0.92, 0.88, 1))
        bc.createMultiBody(0, -1, vis, basePosition=(0, 0, -TABLE_HALF[2]))

    def _piece_shapes(self, piece, z0, z1, color, centred=True):
        """Collision and visual shape ids of one convex piece extruded from z0 to z1, and its centre.

        ``centred``: vertices relative to the piece centre (the body goes there), else as given.
        """
        bc, n = self.bc, len(piece)
        c = piece.mean(axis=0) if centred else np.zeros(2)
        v = [[x - c[0], y - c[1], z] for z in (z0, z1) for x, y in piece]
        col = bc.createCollisionShape(pybullet.GEOM_MESH, vertices=v)
        tri = []
        for k in range(1, n - 1):  # fan triangulation of the convex caps
            tri += [0, k + 1, k, n, n + k, n + k + 1]
        for k in range(n):  # side walls
            a, b = k, (k + 1) % n
            tri += [a, b, n + b, a, n + b, n + a]
        vis = bc.createVisualShape(pybullet.GEOM_MESH, vertices=v, indices=tri, rgbaColor=color)
        return col, vis, [float(c[0]), float(c[1]), 0.0]

    def _prism_body(self, polygon, z0, z1, color):
        """Static bodies (one per convex piece) of a fixed part."""
        ids = []
        for piece in convex_pieces(polygon):
            col, vis, c = self._piece_shapes(piece, z0, z1, color)
            body = self.bc.createMultiBody(0, col, vis, basePosition=c)
            self.bc.changeDynamics(body, -1, collisionMargin=self.settings.collision_margin_m,
                                   lateralFriction=self.settings.friction,
                                   contactProcessingThreshold=self.settings.contact_threshold_m)
            ids.append(body)
        return ids

    def _gantry(self):
        """Fixed base; links x carriage, y carriage, wrist. No collision shapes on the links."""
        bc, s = self.bc, self.settings
        m = s.link_mass_kg
        body = bc.createMultiBody(
            baseMass=0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=-1, basePosition=(0, 0, 0),
            linkMasses=[m, m, m], linkCollisionShapeIndices=[-1, -1, -1], linkVisualShapeIndices=[-1, -1, -1],
            linkPositions=[[0, 0, 0]] * 3, linkOrientations=[[0, 0, 0, 1]] * 3,
            linkInertialFramePositions=[[0, 0, 0]] * 3, linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3,
            linkParentIndices=[0, 1, 2],
            linkJointTypes=[pybullet.JOINT_PRISMATIC, pybullet.JOINT_PRISMATIC, pybullet.JOINT_REVOLUTE],
            linkJointAxis=[[1, 0, 0], [0, 1, 0], [0, 0, 1]])
        lim = self.limits.arrays()
        for j in range(3):
            bc.changeDynamics(body, j, linearDamping=0, angularDamping=0, jointDamping=0,
                              jointLowerLimit=lim["lower"][j], jointUpperLimit=lim["upper"][j],
                              jointLimitForce=10 * lim["max_force"][j], localInertiaDiagonal=[s.link_inertia_kg_m2] * 3)
        return body

    def _peg(self, start):
        """The peg: one rigid body per convex piece, each welded to the wrist (the gripper).

        Separate bodies because pybullet ignores a collision margin set on a multibody link
        (it stays 1 mm, i.e. a peg 2 mm wider with rounded corners); on a base it holds.
        """
        bc, s = self.bc, self.settings
        gap = s.peg_z_gap_m
        c, sn = np.cos(self.grasp_rad), np.sin(self.grasp_rad)
        held = self.scene.moving.polygon @ np.array([[c, sn], [-sn, c]])  # in the wrist frame
        pieces = convex_pieces(held)
        ids, centres = [], []
        for piece in pieces:
            col, vis, c = self._piece_shapes(piece, gap, self.scene.thickness - gap, PEG_COLOR)
            pos, orn = _world(start, c)
            b = bc.createMultiBody(s.peg_mass_kg / len(pieces), col, vis, basePosition=pos, baseOrientation=orn)
            bc.changeDynamics(b, -1, collisionMargin=s.collision_margin_m, lateralFriction=s.friction,
                              linearDamping=0, angularDamping=0, contactProcessingThreshold=s.contact_threshold_m)
            cid = bc.createConstraint(self.gantry, 2, b, -1, pybullet.JOINT_FIXED, [0, 0, 0],
                                      parentFramePosition=c, childFramePosition=[0, 0, 0])
            bc.changeConstraint(cid, maxForce=s.grip_force_n, erp=s.grip_erp)
            ids.append(b)
            centres.append(c)
        return ids, np.array(centres)[:, :2]

    def peg_pose(self):
        """The peg's actual pose (x, y, theta) from its first piece (not the joint readings)."""
        pos, orn = pybullet.getBasePositionAndOrientation(self.peg_ids[0], physicsClientId=self.cid)
        th = pybullet.getEulerFromQuaternion(orn)[2]
        c, s = np.cos(th), np.sin(th)
        cx, cy = self.peg_centres[0]
        return np.array([pos[0] - (c * cx - s * cy), pos[1] - (s * cx + c * cy), th + self.grasp_rad])

    # --- control and state --------------------------------------------------------------
    def command(self, q, qd=(0.0, 0.0, 0.0)):
        """Position control toward q with velocity feed-forward qd (force-capped)."""
        lim, s = self._lim, self.settings
        for j in range(3):
            pybullet.setJointMotorControl2(
                self.gantry, j, pybullet.POSITION_CONTROL, targetPosition=float(q[j]),
                targetVelocity=float(qd[j]), force=float(lim["max_force"][j]), positionGain=s.position_gain,
                velocityGain=s.velocity_gain, maxVelocity=float(lim["max_velocity"][j]), physicsClientId=self.cid)

    def force_xy(self, force, theta, theta_rate=0.0):
        """Force control of x, y (generalised forces (2,), N, capped) with theta position-controlled.

        Explicit torque control of the light wrist would be unstable at stiff gains and 1 kHz;
        the translational axes carry the force references.
        """
        lim, s = self._lim, self.settings
        f = np.clip(np.asarray(force, dtype=float), -lim["max_force"][:2], lim["max_force"][:2])
        bc = self.bc
        bc.setJointMotorControlArray(self.gantry, [0, 1], pybullet.VELOCITY_CONTROL, forces=[0.0, 0.0])
        bc.setJointMotorControlArray(self.gantry, [0, 1], pybullet.TORQUE_CONTROL, forces=f.tolist())
        bc.setJointMotorControl2(self.gantry, 2, pybullet.POSITION_CONTROL, targetPosition=float(theta),
                                 targetVelocity=float(theta_rate), force=float(lim["max_force"][2]),
                                 positionGain=s.position_gain, velocityGain=s.velocity_gain,
                                 maxVelocity=float(lim["max_velocity"][2]))
        return f

    def hold(self, q):
        """Hold position q (zero velocity)."""
        self.command(q, (0.0, 0.0, 0.0))

    def step(self, n=1):
        for _ in range(n):
            pybullet.stepSimulation(physicsClientId=self.cid)
        self.time += n * self.dt

    def state(self):
        """Joint positions (3,), velocities (3,)."""
        st = self.bc.getJointStates(self.gantry, self.joints)
        return np.array([s[0] for s in st]), np.array([s[1] for s in st])

    def contact_force(self):
        """Sum of contact normal forces (N) on the peg, per fixed part (dict) and deepest penetration (m)."""
        per, depth = {}, 0.0
        for peg in self.peg_ids:
            for p in pybullet.getContactPoints(bodyA=peg, physicsClientId=self.cid):
                name = self.owner.get(p[2])
                if name is not None:
                    per[name] = per.get(name, 0.0) + p[9]
                    depth = max(depth, -p[8])
        return float(sum(per.values())), per, depth

    def contacts(self):
        """What the contact sensors report: one row per touching point between the peg and a
        fixed part, as (part name, point (2,) on the part [m], normal (2,) pointing from the part
        toward the peg, normal force [N]); points without force are left out."""
        out = []
        for peg in self.peg_ids:
            for p in pybullet.getContactPoints(bodyA=peg, physicsClientId=self.cid):
                name = self.owner.get(p[2])
                if name is not None and p[9] > 0.0:
                    n = np.array(p[7][:2])
                    norm = float(np.hypot(*n))
                    out.append((name, np.array(p[6][:2]), n / norm if norm > 1e-9 else n, float(p[9])))
        return out

    def close(self):
        try:
            self.bc.disconnect()
        except pybullet.error:
            pass


def _world(pose, c):
    """Base position and quaternion of a peg piece centred at body point c, at pose."""
    cs, sn = np.cos(pose[2]), np.sin(pose[2])
    pos = [pose[0] + cs * c[0] - sn * c[1], pose[1] + sn * c[0] + cs * c[1], 0.0]
    return pos, pybullet.getQuaternionFromEuler([0.0, 0.0, float(pose[2])])
