"""``armlab bench replay``: size and generation time of a replay page.

The run replayed is the nominal S-curve (2.9) of Tables 2.5-2.6 on the right arm,
logged at 100 Hz for ``--duration`` s, with a ghost (the same family at half the
rates B) unless ``--no-ghost``; the page is built ``--repeat`` times, best kept.

Target (issue 13): a replay page <= 10 MB for a 6 s run.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from armlab.cli import positive_float, positive_int

NAME = "replay"
HELP = "size (MB) and build time of a self-contained HTML replay page of a 6 s arm motion"


def register(parser) -> None:
    parser.add_argument("--duration", type=positive_float, default=6.0,
                        help="replayed seconds, logged at 100 Hz (default 6)")
    parser.add_argument("--fps", type=positive_float, default=None,
                        help="frames per second of the page (default: the replay's, 30)")
    parser.add_argument("--no-ghost", action="store_true", help="no desired-motion ghost")
    parser.add_argument("--repeat", type=positive_int, default=3,
                        help="pages built, fastest kept (default 3)")


def run(args) -> dict:
    from armlab.diagrams.replay import DEFAULT_FPS, write_replay_html
    from armlab.optimization.trajectory import seed_trajectory

    fps = DEFAULT_FPS if args.fps is None else args.fps
    traj = seed_trajectory()
    t = np.arange(int(round(args.duration / 0.01)) + 1) * 0.01
    q = traj.evaluate(t)["q"].T
    q_des = None if args.no_ghost else traj.with_B(0.5 * traj.B).evaluate(t)["q"].T
    best = None
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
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
        "repeat": args.repeat,
        "target_page_MB": 10.0,
    }
