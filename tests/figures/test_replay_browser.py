"""A replay page draws the arm in a real browser: headless Chromium, no network, a screenshot.

Chromium comes from the system's package manager (``.ci/run`` installs Debian's
``chromium`` when missing). The test skips, saying why, only when no Chromium-family
browser is on the PATH (or in ``$ARMLAB_CHROMIUM``).

What "draws" means: the Baxter's links are dark red and the ghost light blue; the
screenshot must show enough pixels of each. The control, an empty Meshcat page
(background, grid and world triad only), shows almost none, so the test can fail:
WebGL not working gives a black or white frame, a scene without the robot gives
the control's picture.
"""

import os
import shutil
import subprocess
import warnings

import numpy as np
import pytest

from armlab.figures.replay import write_replay_html
from armlab.optimization.trajectory import seed_trajectory

#: Flags that work headless in a container without GPU or network (Chromium 150):
#: software WebGL through ANGLE's SwiftShader must be asked for explicitly (the
#: automatic fallback is deprecated); without the background-networking switches a
#: closed network stalls start-up; every host resolves to nothing, so the page can
#: only draw from what it carries.
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--host-resolver-rules=MAP * ~NOTFOUND", "--window-size=800,600",
    "--hide-scrollbars", "--virtual-time-budget=500",
)
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def _browser():
    candidates = [os.environ.get("ARMLAB_CHROMIUM")] + [shutil.which(b) for b in BROWSERS]
    found = next((c for c in candidates if c and os.access(c, os.X_OK)), None)
    if found is None:
        reason = ("no Chromium found (looked for $ARMLAB_CHROMIUM and " + ", ".join(BROWSERS)
                  + "); install one, e.g. `apt-get install chromium` (.ci/run does)")
        warnings.warn(reason)
        pytest.skip(reason)
    return found


def screenshot(page, png, browser) -> np.ndarray:
    """RGB pixels of ``page`` rendered by headless ``browser`` into ``png``."""
    from PIL import Image

    profile = png.parent / f"{png.stem}-profile"
    cmd = [browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
           f"--screenshot={png}", page.resolve().as_uri()]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert png.is_file(), f"no screenshot (exit {run.returncode}): {run.stderr[-2000:]}"
    return np.asarray(Image.open(png).convert("RGB")).astype(int)


def _counts(rgb):
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return {"red": int(((r > g + 40) & (r > b + 40)).sum()), "blue": int((b > r + 40).sum()),
            "std": float(rgb.std(axis=(0, 1)).mean())}


def test_replay_page_draws_the_arm_and_its_ghost_offline(tmp_path):
    browser = _browser()
    traj = seed_trajectory()
    t = np.arange(601) * 0.01
    q = traj.evaluate(t)["q"].T
    q_des = q.copy()
    q_des[:, 0] -= 0.8  # S0 turned away from the camera: neither copy hides the other
    page = tmp_path / "replay.html"
    write_replay_html(page, t, q, q_des=q_des)
    from pydrake.geometry import Meshcat, MeshcatParams

    control = tmp_path / "empty.html"
    control.write_text(Meshcat(MeshcatParams(host="localhost")).StaticHtml())

    shot = _counts(screenshot(page, tmp_path / "replay.png", browser))
    empty = _counts(screenshot(control, tmp_path / "empty.png", browser))
    # 800 x 600 = 480 000 pixels; the arm covers ~2100 red and the ghost ~2400 blue ones,
    # the empty scene ~90 and ~120 (the world triad's x and z axes).
    assert empty["std"] > 10, f"control did not render: {empty}"
    assert empty["red"] < 300 and empty["blue"] < 300, empty
    assert shot["std"] > 10, f"blank screenshot: {shot}"
    assert shot["red"] >= 1000, f"arm not drawn: {shot}"
    assert shot["blue"] >= 1000, f"ghost not drawn: {shot}"
