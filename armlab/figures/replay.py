"""Self-contained HTML replay pages of logged joint motions (Drake's Meshcat recording).

A run's logged joint angles q(t) (and, where there is one, the desired q_des(t) as a
translucent "ghost") are played back on the arm's visual geometry: a kinematic
MultibodyPlant + SceneGraph + MeshcatVisualizer, one ``ForcedPublish`` per frame
under ``StartRecording``, then ``PublishRecording`` and ``Meshcat.StaticHtml()``.
The page inlines meshcat.js and the animation, so it opens offline from disk with no
server. (The only URLs in it are inside meshcat.js's WebXR code path, a controller
profile CDN used in VR mode only, and a link on the VR button; nothing is fetched
when the page is viewed.) Meshcat starts a local web server on localhost while
the page is generated; it is shut down afterwards.

Meshcat is imported lazily: batch runs that never ask for a page never load it.

Use (a ``delay run`` of the right arm, its 100 Hz state log and desired path)::

    path = check_html_path(args.html)   # before the run: a bad path fails at once
    run = simulate_experiment(exp, duration)
    write_replay_html(path, run.t, run.x[:, :7], q_des=run.q_des)

and for the Ch. 4 two-link arm ``urdf_text=TWO_LINK_URDF.read_text()`` with q (K, 2).

Size and frame rate: the page is 2.2 MB of viewer code plus, per frame, one pose per
moving body (~1.4 kB per frame for one Baxter arm, ~2.8 kB with its ghost). The
default 30 frames/s (the log, typically 100 Hz or faster, is linearly interpolated to
the frame times) gives a 6 s one-arm replay with its ghost of 2.7 MB (3.2 MB at 60
frames/s), well under the 10 MB target; ``tests/diagrams/test_replay.py`` checks it.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.io import atomic_write_text, check_output_file
from armlab.models.arm import load_arm
from armlab.models.baxter_urdf import ARMS, PACKAGE_XML, arm_joint_names
from armlab.models.options import ModelOptions
from armlab.models.visual_urdf import make_visual_scene

#: Frames per second of the replay (the log is interpolated to these frame times).
DEFAULT_FPS = 30.0
#: Frames above this count are refused: a page of more would pass ~50 MB.
MAX_FRAMES = 20_000


def check_html_path(path: str | Path) -> Path:
    """``path`` as a Path if an HTML page can be written there, else ArmlabInputError
    (:func:`armlab.io.check_output_file` for ``--html``: missing folders on the way are
    created when the page is written)."""
    return check_output_file(path, "--html")


@dataclass(frozen=True)
class ReplayInfo:
    """What was written.

    Attributes:
        path: the page (None when only the text was asked for).
        size_bytes: size of the page.
        frames: number of animation frames.
        fps: frames per second.
        duration_s: replayed time span (last minus first log time).
        ghost: whether the desired motion is shown.
        generation_s: wall time to build the page.
    """

    path: Path | None
    size_bytes: int
    frames: int
    fps: float
    duration_s: float
    ghost: bool
    generation_s: float

    def as_dict(self) -> dict:
        return {"path": None if self.path is None else str(self.path),
                "size_bytes": self.size_bytes, "frames": self.frames, "fps": self.fps,
                "duration_s": self.duration_s, "ghost": self.ghost,
                "generation_s": self.generation_s}


def _check_log(times, q, q_des):
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size < 1:
        raise ArmlabInputError(f"times must be a 1-D array of at least one sample, got shape "
                               f"{times.shape}")
    if not np.all(np.isfinite(times)):
        raise ArmlabInputError(f"times[{int(np.flatnonzero(~np.isfinite(times))[0])}] is not finite")
    if times.size > 1 and np.any(np.diff(times) <= 0):
        k = int(np.flatnonzero(np.diff(times) <= 0)[0])
        raise ArmlabInputError(f"times must increase strictly: times[{k + 1}] = "
                               f"{times[k + 1]!r} <= times[{k}] = {times[k]!r}")
    out = []
    for name, x in (("q", q), ("q_des", q_des)):
        if x is None:
            out.append(None)
            continue
        x = np.asarray(x, dtype=float)
        if x.ndim != 2 or x.shape[0] != times.size:
            raise ArmlabInputError(f"{name} must have shape (K, n) with K = {times.size} log "
                                   f"times, got {x.shape}")
        bad = np.argwhere(~np.isfinite(x))
        if bad.size:
            raise ArmlabInputError(f"{name}[{bad[0][0]}, {bad[0][1]}] is not finite")
        out.append(x)
    if out[1] is not None and out[1].shape != out[0].shape:
        raise ArmlabInputError(f"q_des has shape {out[1].shape}, q has {out[0].shape}")
    return times, out[0], out[1]


def _model(urdf_text, joint_names, n, base_link, package_xmls):
    """The Baxter by default (arms chosen by the joint names), else the given URDF."""
    if urdf_text is not None:
        return urdf_text, joint_names, base_link, tuple(package_xmls)
    if joint_names is None:
        if n not in (7, 14):
            raise ArmlabInputError(f"q has {n} columns: a Baxter log has 7 (right arm) or 14 "
                                   "(both arms); pass joint_names for others")
        joint_names = arm_joint_names("right") + ([] if n == 7 else arm_joint_names("left"))
    arms = tuple(a for a in ARMS if any(j.startswith(f"{a}_") for j in joint_names)) or ("right",)
    text = load_arm("both" if len(arms) == 2 else arms[0], ModelOptions(hand=True),
                    keep_visuals=True).text
    return text, joint_names, base_link or "base", (PACKAGE_XML, *package_xmls)


def _position_indices(plant, instance, joint_names):
    if joint_names is None:
        joints = [plant.get_joint(j) for j in plant.GetJointIndices(instance)]
        joints = sorted((j for j in joints if j.num_positions() == 1),
                        key=lambda j: j.position_start())
        return [j.name() for j in joints], np.array([j.position_start() for j in joints])
    idx = []
    for name in joint_names:
        if not plant.HasJointNamed(name, instance):
            raise ArmlabInputError(f"the model has no joint {name!r}")
        joint = plant.GetJointByName(name, instance)
        if joint.num_positions() != 1:
            raise ArmlabInputError(f"joint {name!r} has {joint.num_positions()} positions; "
                                   "a replay column drives one")
        idx.append(joint.position_start())
    return list(joint_names), np.array(idx)


def _frames(times, fps):
    fps = float(fps)
    if not math.isfinite(fps) or fps <= 0:
        raise ArmlabInputError(f"fps must be a finite number > 0, got {fps!r}")
    duration = float(times[-1] - times[0])
    count = int(math.floor(duration * fps + 1e-9)) + 1
    if count > MAX_FRAMES:
        raise ArmlabInputError(f"{count} frames ({duration:g} s at {fps:g} fps) exceed "
                               f"{MAX_FRAMES}: lower fps")
    return np.arange(count) / fps, duration


def _interp(times, x, t):
    return np.stack([np.interp(t, times, x[:, j]) for j in range(x.shape[1])], axis=1)


def _auto_camera(plant, context, q_frames, idx, instance):
    """Camera framing every body origin over the motion.

    From the front right (x forward, z up), or square to the plane of a planar
    motion (the Ch. 4 two-link arm), slightly from above.
    """
    bodies = [plant.get_body(b) for b in plant.GetBodyIndices(instance)]
    points = []
    q0 = plant.GetPositions(context)
    for qk in q_frames[:: max(1, len(q_frames) // 20)]:
        q = q0.copy()
        q[idx] = qk
        plant.SetPositions(context, q)
        points += [b.EvalPoseInWorld(context).translation() for b in bodies]
    plant.SetPositions(context, q0)
    points = np.array(points)
    lo, hi = points.min(axis=0), points.max(axis=0)
    target = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.3)
    direction = np.array([1.0, -1.0, 0.6]) / np.linalg.norm([1.0, -1.0, 0.6])
    _, spread, axes = np.linalg.svd(points - points.mean(axis=0), full_matrices=False)
    if spread[0] > 0 and spread[-1] < 0.05 * spread[0]:
        normal = axes[-1] if axes[-1] @ direction >= 0 else -axes[-1]
        direction = normal + np.array([0.0, 0.0, 0.25])
        direction /= np.linalg.norm(direction)
    # Body origins miss the links' own extent: a fixed margin on top of the spread.
    return target + (1.1 * radius + 0.7) * direction, target


def _scene(text, ghost: bool, base_link, base_dir, package_xmls, fps):
    """(meshcat, visual scene, its visualizer): the arm (and its ghost) on a local
    Meshcat, quietly."""
    from pydrake.geometry import (
        Meshcat,
        MeshcatParams,
        MeshcatVisualizer,
        MeshcatVisualizerParams,
        Role,
    )

    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(max(level, logging.WARNING))  # no "Meshcat listening at" chatter
    try:
        meshcat = Meshcat(MeshcatParams(host="localhost"))
    finally:
        logger.setLevel(level)
    holder = {}

    def add_visualizer(builder, plant, scene_graph):
        params = MeshcatVisualizerParams(publish_period=1.0 / float(fps),
                                         role=Role.kIllustration)
        holder["vis"] = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)

    scene = make_visual_scene(text, copies=2 if ghost else 1, base_link=base_link,
                              base_dir=base_dir, package_xmls=package_xmls,
                              add_systems=add_visualizer)
    return meshcat, scene, holder["vis"]


def replay_html(times, q, *, q_des=None, urdf_text: str | None = None,
                joint_names=None, base_link: str | None = None,
                base_dir: str | Path | None = None, package_xmls=(),
                fps: float = DEFAULT_FPS, title: str = "armlab replay",
                camera=None) -> tuple[str, ReplayInfo]:
    """A self-contained HTML replay page of a logged joint motion.

    Args:
        times: log times (K,), s, strictly increasing.
        q: logged joint angles (K, n), rad (column j drives ``joint_names[j]``).
        q_des: desired joint angles (K, n), shown as a translucent ghost; or None.
        urdf_text: the model; default the Baxter (arms chosen by ``joint_names``,
            or by n: 7 the right arm, 14 both), with its hand.
        joint_names: the joint of each column; default the Baxter's S0...W2 per arm,
            or for another URDF its single-DOF joints in the plant's order.
        base_link: link welded to the world (default the URDF's root link).
        base_dir: folder for relative mesh paths of ``urdf_text``.
        package_xmls: ``package.xml`` files for its ``package://`` meshes.
        fps: frame rate of the replay; the log is linearly interpolated to it.
        title: the page's title.
        camera: ``(camera_in_world, target_in_world)``; default framed automatically.

    Returns:
        (html text, ReplayInfo with ``path=None``).
    """
    start = time.perf_counter()
    times, q, q_des = _check_log(times, q, q_des)
    frame_t, duration = _frames(times, fps)
    text, joint_names, base_link, package_xmls = _model(
        urdf_text, joint_names, q.shape[1], base_link, package_xmls)

    meshcat, scene, visualizer = _scene(text, q_des is not None, base_link, base_dir,
                                        package_xmls, fps)
    plant = scene.plant
    names, idx = _position_indices(plant, scene.instances[0], joint_names)
    if len(names) != q.shape[1]:
        raise ArmlabInputError(f"q has {q.shape[1]} columns but the model drives "
                               f"{len(names)} joints {names}")
    ghost_idx = None
    if q_des is not None:
        _, ghost_idx = _position_indices(plant, scene.instances[1], names)

    context = scene.diagram.CreateDefaultContext()
    plant_ctx = plant.GetMyContextFromRoot(context)
    vis_ctx = visualizer.GetMyContextFromRoot(context)
    q_frames = _interp(times, q, times[0] + frame_t)
    qd_frames = None if q_des is None else _interp(times, q_des, times[0] + frame_t)
    if camera is None:
        camera = _auto_camera(plant, plant_ctx, q_frames, idx, scene.instances[0])
    meshcat.SetCameraPose(np.asarray(camera[0], float), np.asarray(camera[1], float))

    animation = visualizer.StartRecording(set_transforms_while_recording=True)
    animation.set_loop_mode(animation.LoopMode.kLoopRepeat)
    animation.set_repetitions(1_000_000)  # "forever", as far as a viewer cares
    q_full = plant.GetPositions(plant_ctx)
    for k, t in enumerate(frame_t):
        q_full[idx] = q_frames[k]
        if ghost_idx is not None:
            q_full[ghost_idx] = qd_frames[k]
        context.SetTime(float(t))
        plant.SetPositions(plant_ctx, q_full)
        visualizer.ForcedPublish(vis_ctx)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    html = meshcat.StaticHtml()
    del visualizer, scene, meshcat  # frees the localhost port now
    html = html.replace("<title>Drake MeshCat</title>", f"<title>{_escape(title)}</title>", 1)
    html = _with_caption(html, title, q_des is not None)
    info = ReplayInfo(None, len(html.encode()), len(frame_t), float(fps), duration,
                      q_des is not None, time.perf_counter() - start)
    return html, info


def _caption(title: str, ghost: bool) -> str:
    """The page's own title and legend, fixed over the viewer's top-left corner."""
    legend = ("solid: the arm as it ran; translucent ghost: the desired motion"
              if ghost else "the arm as it ran")
    return ('<div id="armlab-caption" style="position:fixed;top:8px;left:8px;z-index:10;'
            'font:13px sans-serif;background:rgba(255,255,255,0.85);padding:6px 9px;'
            'border-radius:4px;pointer-events:none">'
            f'<div style="font-weight:bold">{_escape(title)}</div>'
            f'<div>{legend}; play, pause and scrub in the Animations panel</div></div>')


def _with_caption(html: str, title: str, ghost: bool) -> str:
    """``html`` with :func:`_caption` as the first element of its body."""
    at = html.find("<body")
    if at < 0:
        return html
    end = html.find(">", at) + 1
    return html[:end] + _caption(title, ghost) + html[end:]


def _escape(text: str) -> str:
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;"))


def write_replay_html(path: str | Path, times, q, **kwargs) -> ReplayInfo:
    """Write :func:`replay_html`'s page to ``path`` atomically; returns its ReplayInfo.

    ``path`` is checked (:func:`check_html_path`) before any work, and the page is
    written to a temporary file renamed into place: complete on disk or absent.
    """
    path = check_html_path(path)
    html, info = replay_html(times, q, **kwargs)
    atomic_write_text(path, html)
    return ReplayInfo(path, info.size_bytes, info.frames, info.fps, info.duration_s,
                      info.ghost, info.generation_s)


def arm_replay_kwargs(arm: str, options: ModelOptions | None = None) -> dict:
    """The ``replay_html`` model arguments of an arm chosen as everywhere else (a
    Baxter preset, or any URDF through ``options``): its text with visuals, its
    joints, its base, the folder of its relative mesh paths."""
    options = options or ModelOptions()
    chain = load_arm(arm, options.with_(hand=True) if options.urdf is None else options,
                     keep_visuals=True)
    base_dir = None if options.urdf is None else Path(options.urdf).resolve().parent
    return {"urdf_text": chain.text, "joint_names": list(chain.joint_names),
            "base_link": chain.base, "base_dir": base_dir,
            "package_xmls": (PACKAGE_XML,) if chain.is_baxter else ()}

