"""Replay pages: size, self-containment, determinism, bad input, atomic writes."""

import re

import numpy as np
import pytest

from armlab.figures import replay
from armlab.errors import ArmlabInputError
from armlab.models.baxter_urdf import arm_joint_names
from armlab.models.two_link import TWO_LINK_URDF
from armlab.optimization.trajectory import seed_trajectory


def _six_seconds_at_100_hz():
    traj = seed_trajectory()
    t = np.arange(601) * 0.01
    return t, traj.evaluate(t)["q"].T, traj.with_B(0.5 * traj.B).evaluate(t)["q"].T


@pytest.fixture(scope="module")
def baxter_page():
    t, q, q_des = _six_seconds_at_100_hz()
    return replay.replay_html(t, q, q_des=q_des)


def test_six_second_replay_with_ghost_is_under_10_mb(baxter_page):
    html, info = baxter_page
    assert info.size_bytes == len(html.encode())
    assert info.size_bytes <= 10_000_000, info
    assert (info.frames, info.fps, info.duration_s, info.ghost) == (181, 30.0, 6.0, True)


def test_page_loads_nothing_from_outside(baxter_page):
    """No markup pulls a resource: scripts, styles, images are all inline."""
    html, _ = baxter_page
    markup = re.sub(r"<script[^>]*>.*?</script>", "<script></script>", html, flags=re.S)
    assert not re.search(r"<(script|link|img|iframe)[^>]*\b(src|href)\s*=", markup, re.I)
    assert "<title>armlab replay</title>" in html


def test_page_shows_its_title_and_legend_on_the_page(baxter_page):
    html, _ = baxter_page
    body = html[html.find("<body"):]
    caption = body[:body.find("</div></div>")]
    assert 'id="armlab-caption"' in caption and "armlab replay" in caption
    assert "translucent ghost: the desired motion" in caption


def test_page_is_deterministic_and_depends_on_the_motion(baxter_page):
    html, _ = baxter_page
    t, q, q_des = _six_seconds_at_100_hz()
    again, _ = replay.replay_html(t, q, q_des=q_des)
    other, _ = replay.replay_html(t, q + 0.1, q_des=q_des)
    assert again == html
    assert other != html


@pytest.mark.parametrize("fps,frames", [(10.0, 61), (60.0, 361)])
def test_frame_count_follows_fps(fps, frames):
    t, q, _ = _six_seconds_at_100_hz()
    _, info = replay.replay_html(t, q, fps=fps)
    assert info.frames == frames and not info.ghost


def test_left_arm_and_two_link_models():
    t, q, _ = _six_seconds_at_100_hz()
    _, info = replay.replay_html(t, q, joint_names=arm_joint_names("left"))
    assert info.frames == 181
    tt = np.linspace(0.0, 2.0, 21)
    qq = np.stack([np.sin(tt), np.cos(tt)], axis=1)
    _, info = replay.replay_html(tt, qq, q_des=qq, urdf_text=TWO_LINK_URDF.read_text())
    assert info.frames == 61 and info.ghost


def test_write_is_atomic_and_reports_path(tmp_path):
    t, q, _ = _six_seconds_at_100_hz()
    out = tmp_path / "sub" / "replay.html"
    info = replay.write_replay_html(out, t[:101], q[:101])
    assert info.path == out and out.stat().st_size == info.size_bytes
    assert sorted(p.name for p in out.parent.iterdir()) == ["replay.html"]


@pytest.mark.parametrize("make_path,match", [
    (lambda d: d, "is a directory"),
    (lambda d: d / "file.txt" / "replay.html", "is not a folder"),
    (lambda d: d / "file.txt" / "deeper" / "replay.html", "is not a folder"),
    (lambda d: "", "is not a file name"),
])
def test_unwritable_html_path_fails_before_any_work(tmp_path, monkeypatch, make_path, match):
    (tmp_path / "file.txt").write_text("x")
    monkeypatch.setattr(replay, "replay_html",
                        lambda *a, **k: pytest.fail("work started before the path check"))
    path = make_path(tmp_path)
    with pytest.raises(ArmlabInputError, match=match) as err:
        replay.write_replay_html(path, [0.0], np.zeros((1, 7)))
    assert "\n" not in str(err.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


def test_failure_after_the_check_leaves_nothing(tmp_path):
    q = np.zeros((3, 7))
    q[2, 4] = np.nan
    with pytest.raises(ArmlabInputError, match=r"q\[2, 4\] is not finite"):
        replay.write_replay_html(tmp_path / "r.html", [0.0, 0.1, 0.2], q)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kwargs,match", [
    ({"times": [0.0, 0.0]}, "increase strictly"),
    ({"times": [[0.0, 1.0]]}, "1-D"),
    ({"times": [0.0, np.inf]}, r"times\[1\] is not finite"),
    ({"q": np.zeros((2, 5))}, "7 .right arm. or 14"),
    ({"q": np.zeros((3, 7))}, r"shape \(K, n\) with K = 2"),
    ({"q_des": np.zeros((2, 6))}, "q_des has shape"),
    ({"fps": 0.0}, "fps must be"),
    ({"fps": float("nan")}, "fps must be"),
    ({"joint_names": ["right_s0"] * 6 + ["right_elbow"]}, "no joint 'right_elbow'"),
    ({"urdf_text": "<robot name='r'><link name='a'/><link name='b'/></robot>",
      "q": np.zeros((2, 1))}, "2 root links"),
    ({"urdf_text": "<robot", "q": np.zeros((2, 1))}, "not well-formed XML"),
])
def test_bad_input_is_one_clear_line(kwargs, match):
    args = {"times": [0.0, 1.0], "q": np.zeros((2, 7))} | kwargs
    with pytest.raises(ArmlabInputError, match=match) as err:
        replay.replay_html(args.pop("times"), args.pop("q"), **args)
    assert "\n" not in str(err.value)


def test_column_count_must_match_the_model():
    with pytest.raises(ArmlabInputError, match="q has 3 columns but the model drives 2"):
        replay.replay_html([0.0, 1.0], np.zeros((2, 3)), urdf_text=TWO_LINK_URDF.read_text())


@pytest.mark.skipif(not __import__("os").path.isdir("/sys/kernel"), reason="needs Linux sysfs")
def test_read_only_folder_is_caught_even_for_root():
    """sysfs refuses new files whatever the permission bits say (root ignores them)."""
    with pytest.raises(ArmlabInputError, match="cannot write --html '/sys/kernel/r.html'"):
        replay.check_html_path("/sys/kernel/r.html")
