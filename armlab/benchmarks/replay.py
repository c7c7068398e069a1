"""``armlab bench replay``: size and generation time of a replay page.

The run replayed is the nominal S-curve (2.9) of Tables 2.5-2.6 on the right arm,
logged at 100 Hz for ``--duration`` s, with a ghost (the same family at half the
rates B) unless ``--no-ghost``; the page is built ``--repeat`` times, best kept.

Target: a replay page <= 10 MB for a 6 s run.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from armlab.benchmarks import Option

NAME = "replay"
HELP = "size (MB) and build time of a self-contained HTML replay page of a 6 s arm motion"


OPTIONS = (
    Option("--duration", 6.0, "positive_float", "replayed seconds, logged at 100 Hz (default 6)"),
    Option("--fps", None, "positive_float",
           "frames per second of the page (default: the replay's, 30)"),
    Option("--no-ghost", False, "flag", "no desired-motion ghost"),
    Option("--repeat", 3, "positive_int", "pages built, fastest kept (default 3)"),
)


def run(duration: float = 6.0, fps: float | None = None, no_ghost: bool = False,
        repeat: int = 3) -> dict:
    from armlab.figures.replay import DEFAULT_FPS, write_replay_html
    from armlab.optimization.trajectory import seed_trajectory

    fps = DEFAULT_FPS if fps is None else fps
    traj = seed_trajectory()
    t = np.arange(int(round(duration / 0.01)) + 1) * 0.01
    q = traj.evaluate(t)["q"].T
    q_des = None if no_ghost else traj.with_B(0.5 * traj.B).evaluate(t)["q"].T
    best = None
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeat):
            start = time.perf_counter()
            info = write_replay_html(Path(tmp) / "replay.html", t, q, q_des=q_des, fps=fps)
            wall = time.perf_counter() - start
            best = wall if best is None else min(best, wall)
    return {
        "page_MB": info.size_bytes / 1e6,
        "page_bytes": info.size_bytes,
        "frames": info.frames,
        "fps": fps,
        "log_samples": int(t.size),
        "duration_s": info.duration_s,
        "ghost": info.ghost,
        "build_s": best,
        "repeat": repeat,
        "target_page_MB": 10.0,
    }
