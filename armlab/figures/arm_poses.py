"""Static pictures of the arm: its visual geometry at given joint angles (Fig. 2.13).

The arm is drawn from its own visual geometry (the Baxter's manufacturer primitives,
see :mod:`armlab.models.baxter_urdf`) placed by the plant's forward kinematics:
each cylinder, box and sphere becomes shaded polygons in one matplotlib 3-D
collection per panel (so that they are depth-sorted together). Headless: Agg only,
no browser, no Meshcat.

Fig. 2.13 of the seed shows the real robot at t = 1, 3, 5, 6 s along the nominal
S-curve (2.9) of Tables 2.5-2.6 and along the optimal one, the nominal as a
"shadow": :func:`plot_fig_2_13` draws the same, the optimal motion solid, the
nominal translucent grey, with both grippers' paths from t = 0 to the panel's time.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Cylinder, Sphere

from armlab.errors import ArmlabInputError
from armlab.io import atomic_savefig
from armlab.models.arm import load_arm
from armlab.models.baxter_urdf import PACKAGE_XML, arm_joint_names, check_arm
from armlab.models.options import ModelOptions
from armlab.models.visual_urdf import VisualScene, make_visual_scene
from armlab.optimization.trajectory import SCurve, check_B, seed_trajectory

#: The seed's sample times of Fig. 2.13, s.
FIG_2_13_TIMES = (1.0, 3.0, 5.0, 6.0)
SHADOW_RGBA = (0.45, 0.45, 0.5, 0.22)
_LIGHT = np.array([0.4, -0.5, 0.75]) / np.linalg.norm([0.4, -0.5, 0.75])


def _cylinder(r, length, n=18):
    a = np.linspace(0.0, 2 * np.pi, n + 1)[:-1]
    ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    lo = np.column_stack([ring, np.full(n, -length / 2)])
    hi = np.column_stack([ring, np.full(n, length / 2)])
    sides = [np.array([lo[i], lo[(i + 1) % n], hi[(i + 1) % n], hi[i]]) for i in range(n)]
    return sides + [lo[::-1], hi]


def _box(size):
    x, y, z = np.asarray(size) / 2
    c = np.array([[sx * x, sy * y, sz * z] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return [c[list(f)] for f in faces]


def _sphere(r, n=10):
    th, ph = np.linspace(0, np.pi, n + 1), np.linspace(0, 2 * np.pi, 2 * n + 1)
    p = r * np.stack([np.outer(np.sin(th), np.cos(ph)), np.outer(np.sin(th), np.sin(ph)),
                      np.outer(np.cos(th), np.ones_like(ph))], axis=-1)
    return [np.array([p[i, j], p[i + 1, j], p[i + 1, j + 1], p[i, j + 1]])
            for i in range(n) for j in range(2 * n)]


def _polygons(shape):
    if isinstance(shape, Cylinder):
        return _cylinder(shape.radius(), shape.length())
    if isinstance(shape, Box):
        return _box(shape.size())
    if isinstance(shape, Sphere):
        return _sphere(shape.radius())
    return []  # meshes: a replay shows them; the static figure draws primitives only


class ArmDrawer:
    """Polygons of a visual scene's geometry at joint angles q (one instance).

    Args:
        scene: a :class:`armlab.models.visual_urdf.VisualScene` (copy 0 is drawn).
        joint_names: the joint of each entry of q.
    """

    def __init__(self, scene: VisualScene, joint_names):
        self.scene = scene
        plant = scene.plant
        self.context = plant.CreateDefaultContext()
        self.idx = np.array([plant.GetJointByName(j, scene.instances[0]).position_start()
                             for j in joint_names])
        inspector = scene.scene_graph.model_inspector()
        self.parts = []  # (body, X_BG, local polygons, rgba)
        for b in plant.GetBodyIndices(scene.instances[0]):
            body = plant.get_body(b)
            frame = plant.GetBodyFrameIdIfExists(b)
            if frame is None:
                continue
            for gid in inspector.GetGeometries(frame):
                props = inspector.GetIllustrationProperties(gid)
                if props is None:
                    continue
                rgba = props.GetPropertyOrDefault("phong", "diffuse", None)
                rgba = (0.8, 0.8, 0.8, 1.0) if rgba is None else tuple(rgba.rgba)
                polys = _polygons(inspector.GetShape(gid))
                if polys:
                    self.parts.append((body, inspector.GetPoseInFrame(gid), polys, rgba))

    def set_q(self, q):
        full = self.scene.plant.GetPositions(self.context)
        full[self.idx] = np.asarray(q, dtype=float)
        self.scene.plant.SetPositions(self.context, full)

    def polygons(self, q, rgba_override=None):
        """World-frame polygons and their shaded RGBA colours at joint angles q."""
        self.set_q(q)
        polys, colours = [], []
        for body, X_BG, local, rgba in self.parts:
            X_WG = body.EvalPoseInWorld(self.context) @ X_BG
            R, p = X_WG.rotation().matrix(), X_WG.translation()
            base = np.array(rgba if rgba_override is None else rgba_override, dtype=float)
            for poly in local:
                world = poly @ R.T + p
                n = np.cross(world[1] - world[0], world[2] - world[0])
                norm = np.linalg.norm(n)
                shade = 0.45 + 0.55 * (abs(n @ _LIGHT) / norm if norm > 0 else 1.0)
                colours.append(np.concatenate([np.clip(base[:3] * shade, 0, 1), base[3:]]))
                polys.append(world)
        return polys, colours

    def point(self, q, body_name: str) -> np.ndarray:
        self.set_q(q)
        plant = self.scene.plant
        return plant.GetBodyByName(body_name, self.scene.instances[0]).EvalPoseInWorld(
            self.context).translation()


def baxter_drawer(arm: str = "right") -> ArmDrawer:
    """An :class:`ArmDrawer` of one Baxter arm (with its hand and gripper)."""
    check_arm(arm)
    scene = make_visual_scene(load_arm(arm, ModelOptions(hand=True), keep_visuals=True).text,
                              base_link="base",
                              package_xmls=(PACKAGE_XML,))
    return ArmDrawer(scene, arm_joint_names(arm))


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_fig_2_13(B_optimal, B_nominal=None, times=FIG_2_13_TIMES, arm: str = "right",
                  trajectory: SCurve | None = None, view=(22.0, -35.0)):
    """Fig. 2.13: the arm at ``times`` along the optimal S-curve, the nominal as a shadow.

    Args:
        B_optimal: the optimal rates B (7,), e.g. ``"B"`` of
            ``armlab energy optimize --method nlp --json``; within (2.15)-(2.16).
        B_nominal: the nominal rates; default Table 2.6's.
        times: sample times, s (the seed's 1, 3, 5, 6 s).
        arm: ``"right"`` or ``"left"``.
        trajectory: the S-curve family (A, C, D); default :func:`seed_trajectory`.
        view: (elevation, azimuth) of the 3-D view, degrees.

    Returns:
        A matplotlib Figure with one 3-D panel per time.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    trajectory = trajectory or seed_trajectory()
    B_opt = check_B(B_optimal, "B_optimal")
    B_nom = trajectory.B if B_nominal is None else check_B(B_nominal, "B_nominal")
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)) or np.any(times < 0):
        raise ArmlabInputError(f"times must be finite sample times >= 0 s, got {times.tolist()!r}")
    drawer = baxter_drawer(arm)
    tip = f"{arm}_gripper"
    path_t = np.linspace(0.0, float(times.max()), 121)
    q_path = {k: trajectory.evaluate(path_t, B=B)["q"].T for k, B in
              (("optimal", B_opt), ("nominal", B_nom))}
    tips = {k: np.array([drawer.point(q, tip) for q in v]) for k, v in q_path.items()}

    plt = _plt()
    fig = plt.figure(figsize=(4.2 * times.size, 4.6))
    panels, everything = [], []
    for i, t in enumerate(times):
        ax = fig.add_subplot(1, times.size, i + 1, projection="3d")
        polys, colours = [], []
        for key, B, rgba in (("nominal", B_nom, SHADOW_RGBA), ("optimal", B_opt, None)):
            q = trajectory.evaluate(np.array([t]), B=B)["q"][:, 0]
            p, c = drawer.polygons(q, rgba)
            polys += p
            colours += c
        ax.add_collection3d(Poly3DCollection(polys, facecolors=colours, edgecolors="none"),
                            autolim=False)  # limits are set below, equal for all panels
        upto = path_t <= t + 1e-12
        for key, style in (("optimal", dict(color="#7a1010", lw=1.4)),
                           ("nominal", dict(color="0.45", lw=1.2, ls="--"))):
            xyz = tips[key][upto]
            ax.plot(xyz[:, 0], xyz[:, 1], xyz[:, 2], label=f"{key} gripper path", **style)
        ax.set_title(f"({'abcdefgh'[i % 8]}) t = {t:g} s")
        everything.append(np.concatenate([np.concatenate(polys), tips["optimal"],
                                          tips["nominal"]]))
        panels.append(ax)
    pts = np.concatenate(everything)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) * 1.02
    for ax in panels:
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1), zoom=0.85)  # room for the z label
        ax.view_init(*view)
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.set_zlabel("z (m)", fontsize=8)
        ax.tick_params(labelsize=7)
    panels[0].legend(loc="upper left", fontsize=7)
    fig.suptitle("Optimal S-curve motion (solid) and nominal (shadow), "
                 f"{arm} arm (Fig. 2.13)")
    fig.set_layout_engine("tight", rect=(0, 0, 1, 0.94))
    return fig


def write_fig_2_13(path: str | Path, B_optimal, **kwargs) -> Path:
    """Draw :func:`plot_fig_2_13` and write it as PNG atomically; returns the path."""
    return atomic_savefig(plot_fig_2_13(B_optimal, **kwargs), path, dpi=110)
