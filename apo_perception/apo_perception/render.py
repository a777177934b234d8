"""Stereo rendering of a scene with pybullet's TinyRenderer (DIRECT mode, no GPU).

Every part is a textured prism (procedural texture, one per part, seeded), the table is
a textured plane at z = 0 and a "hand" (a textured box or capsule above the moving part)
can occlude part of it. Images are rendered at ``SUPERSAMPLE`` x the resolution and
area-averaged (anti-aliasing), then blurred slightly and given Gaussian sensor noise.
How it looks (texture scale and contrast, light, noise, the hand's shape and size) is a
``RenderStyle``; the default is the bundled bags' look.
"""

import os
import tempfile
from dataclasses import dataclass

import cv2
import numpy as np
import pybullet as p
from pybullet_utils import bullet_client

from apo_perception.prisms import Prism, prism_mesh, scene_prisms, texture_span

SUPERSAMPLE = 2
BLUR_SIGMA_PX = 0.6
NOISE_SIGMA = 1.0  # grey levels (of 255)
NEAR_M, FAR_M = 0.05, 3.0
TEXTURE_PX = 1024
TEXTURE_FEATURE_M = 0.0012  # blob size of the procedural texture on the part
HAND_SIZE_M = (0.03, 0.022, 0.02)  # x, y extent and height of the hand box
HAND_GAP_M = 0.012  # hand bottom above the moving part's top face
TABLE_HALF_M = 0.3
TABLE_CONTRAST = 0.0  # a plain table: nothing to match there, and it keeps bags small


@dataclass(frozen=True)
class RenderStyle:
    """The look of a rendering: texture, light, sensor noise and the occluding hand."""

    texture_feature_m: float = TEXTURE_FEATURE_M
    texture_contrast: float = 1.0
    light_direction: tuple = (0.3, 0.5, 1.0)
    noise_sigma: float = NOISE_SIGMA
    blur_sigma_px: float = BLUR_SIGMA_PX
    hand_shape: str = "box"  # box | capsule (its axis along the part's y)
    hand_size_m: tuple = HAND_SIZE_M  # x, y extent and height (capsule: diameter, length, -)
    hand_gap_m: float = HAND_GAP_M


DEFAULT_STYLE = RenderStyle()


def procedural_texture(rng, span_m, contrast=1.0, base=128, feature_m=TEXTURE_FEATURE_M):
    """A grey RGB texture (TEXTURE_PX^2, 3) uint8 with blobs of ~``feature_m`` on ``span_m``."""
    sigma = max(1.0, feature_m / span_m * TEXTURE_PX)
    img = cv2.GaussianBlur(rng.standard_normal((TEXTURE_PX, TEXTURE_PX)).astype(np.float32), (0, 0), sigma)
    img += 0.5 * cv2.GaussianBlur(rng.standard_normal((TEXTURE_PX, TEXTURE_PX)).astype(np.float32), (0, 0), sigma * 4)
    img = base + contrast * 60.0 * img / img.std()
    img = np.clip(img, 10, 245).astype(np.uint8)
    return np.repeat(img[:, :, None], 3, axis=2)


def hand_size(scene, size=HAND_SIZE_M):
    """(x, y, z) extent [m] of the hand box: ``size``, narrowed for small parts."""
    ext = np.ptp(scene.moving.polygon, axis=0)
    hx, hy, hz = size
    return min(hx, 1.5 * ext[0]), min(hy, 0.4 * ext[1]), hz


class StereoRenderer:
    """Renders a scene's stereo pair for moving-part poses; one DIRECT client per instance."""

    def __init__(self, scene, rig, seed=0, hand=True, style=DEFAULT_STYLE):
        self.scene, self.rig, self.style = scene, rig, style
        self.rng = np.random.default_rng(seed)
        self.client = bullet_client.BulletClient(p.DIRECT)
        self._tmp = tempfile.TemporaryDirectory(prefix="apo_tex_")
        self.bodies = {}
        for k, prism in enumerate(scene_prisms(scene)):
            self.bodies[prism.name] = self._add_prism(prism, contrast=style.texture_contrast, base=110 + 15 * (k % 3))
        table = Prism("table", np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * TABLE_HALF_M, -0.01, 0.0)
        self._add_prism(table, contrast=TABLE_CONTRAST, base=90)
        self.hand = None
        if hand:
            hx, hy, hz = hand_size(scene, style.hand_size_m)
            if style.hand_shape == "capsule":
                self.hand = self._add_capsule(hx / 2, hy, contrast=0.8, base=170)
            elif style.hand_shape == "box":
                box = Prism("hand", np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]) / 2, 0.0, hz)
                self.hand = self._add_prism(box, contrast=0.8, base=170)
            else:
                raise ValueError(f"unknown hand shape {style.hand_shape!r} (box or capsule)")
        self.set_hand(None)

    def _texture(self, name, span, contrast, base):
        path = os.path.join(self._tmp.name, f"{name}_{len(self.bodies)}.png")
        cv2.imwrite(path, procedural_texture(self.rng, span, contrast, base, self.style.texture_feature_m))
        return self.client.loadTexture(path)

    def _add_prism(self, prism, contrast, base):
        v, idx, uv, n = prism_mesh(prism)
        tex = self._texture(prism.name, texture_span(prism), contrast, base)
        c = self.client
        vs = c.createVisualShape(p.GEOM_MESH, vertices=v.tolist(), indices=idx.tolist(), uvs=uv.tolist(), normals=n.tolist())
        body = c.createMultiBody(baseVisualShapeIndex=vs)
        c.changeVisualShape(body, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1])
        return body

    def _add_capsule(self, radius, length, contrast, base):
        """A textured capsule lying along y (a finger), its lowest point at the body origin."""
        c = self.client
        tex = self._texture("hand", 2 * np.pi * radius, contrast, base)
        axis = c.getQuaternionFromEuler([np.pi / 2, 0, 0])
        vs = c.createVisualShape(p.GEOM_CAPSULE, radius=radius, length=max(length - 2 * radius, 1e-4),
                                 visualFramePosition=[0, 0, radius], visualFrameOrientation=axis)
        body = c.createMultiBody(baseVisualShapeIndex=vs)
        c.changeVisualShape(body, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1])
        return body

    def set_moving(self, pose):
        """Place the moving part at a planar pose (x, y, theta)."""
        x, y, th = (float(a) for a in pose)
        q = self.client.getQuaternionFromEuler([0, 0, th])
        self.client.resetBasePositionAndOrientation(self.bodies[self.scene.moving.name], [x, y, 0.0], q)

    def set_hand(self, hand_pose):
        """Put the hand at (x, y, theta, z_bottom), or out of view (None)."""
        if self.hand is None:
            return
        x, y, th, z = hand_pose if hand_pose is not None else (0.0, 0.0, 0.0, -5.0)
        q = self.client.getQuaternionFromEuler([0, 0, float(th)])
        self.client.resetBasePositionAndOrientation(self.hand, [float(x), float(y), float(z)], q)

    def render(self, pose, hand_pose=None, noise=True):
        """Left and right mono8 images (H, W) for the moving part at ``pose``."""
        self.set_moving(pose)
        self.set_hand(hand_pose)
        return tuple(self._image(T, noise) for T in (self.rig.T_world_left, self.rig.T_world_right))

    def _matrices(self, T_world_cam, hires):
        gl = T_world_cam @ np.diag([1.0, -1.0, -1.0, 1.0])
        view = np.linalg.inv(gl)
        r = hires
        left = -NEAR_M * (r.cx + 0.5) / r.fx
        right = NEAR_M * (r.width - r.cx - 0.5) / r.fx
        top = NEAR_M * (r.cy + 0.5) / r.fy
        bottom = -NEAR_M * (r.height - r.cy - 0.5) / r.fy
        proj = self.client.computeProjectionMatrix(left, right, bottom, top, NEAR_M, FAR_M)
        return view.T.ravel().tolist(), proj

    def _raw(self, T_world_cam):
        hires = self.rig.scaled(SUPERSAMPLE)
        view, proj = self._matrices(T_world_cam, hires)
        _, _, rgb, depth, _ = self.client.getCameraImage(
            hires.width, hires.height, view, proj, renderer=p.ER_TINY_RENDERER,
            flags=p.ER_NO_SEGMENTATION_MASK, lightDirection=list(self.style.light_direction), shadow=0,
        )
        rgb = np.asarray(rgb, np.uint8).reshape(hires.height, hires.width, 4)[:, :, :3]
        depth = np.asarray(depth, np.float32).reshape(hires.height, hires.width)
        return rgb, depth

    def _image(self, T_world_cam, noise):
        rgb, _ = self._raw(T_world_cam)
        grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32)
        grey = cv2.resize(grey, (self.rig.width, self.rig.height), interpolation=cv2.INTER_AREA)
        if self.style.blur_sigma_px > 0:
            grey = cv2.GaussianBlur(grey, (0, 0), self.style.blur_sigma_px)
        if noise and self.style.noise_sigma > 0:
            grey += self.rng.normal(0.0, self.style.noise_sigma, grey.shape).astype(np.float32)
        return np.clip(np.rint(grey), 0, 255).astype(np.uint8)

    def depth(self, T_world_cam):
        """Metric depth (z along the optical axis) at the full-resolution supersampled grid."""
        _, d = self._raw(T_world_cam)
        return FAR_M * NEAR_M / (FAR_M - (FAR_M - NEAR_M) * d)

    def close(self):
        self.client.disconnect()
        self._tmp.cleanup()
