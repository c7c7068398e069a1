"""Fig. 2.13: arm poses drawn from the plant's kinematics and the visual geometry."""

import numpy as np
import pytest

from armlab.figures import arm_poses
from armlab.errors import ArmlabInputError
from armlab.optimization.trajectory import B_MAX, B_MIN, seed_trajectory

#: An optimum of the kind `armlab energy optimize --method nlp --json` prints (S0, S1,
#: E1 at the lower bound, E0 and W0 at the upper one); any B in the bounds will do.
B_OPT = np.array([B_MIN[0], B_MIN[1], B_MAX[2], B_MIN[3], B_MAX[4], 0.0531, 0.0225])


@pytest.fixture(scope="module")
def drawer():
    return arm_poses.baxter_drawer("right")


@pytest.mark.parametrize("seed", [0, 1])
def test_drawn_geometry_sits_where_scene_graph_puts_it(drawer, seed):
    """Each part's polygons == its local shape moved by SceneGraph's own world pose."""
    scene = drawer.scene
    q = np.random.default_rng(seed).uniform(-1.2, 1.2, 7)
    drawer.set_q(q)
    ctx = scene.diagram.CreateDefaultContext()
    scene.plant.SetPositions(scene.plant.GetMyContextFromRoot(ctx),
                             scene.plant.GetPositions(drawer.context))
    query = scene.scene_graph.get_query_output_port().Eval(
        scene.scene_graph.GetMyContextFromRoot(ctx))
    inspector = query.inspector()
    polys, _ = drawer.polygons(q)
    k = 0
    for body, X_BG, local, _ in drawer.parts:
        frame = scene.plant.GetBodyFrameIdOrThrow(body.index())
        (gid,) = [g for g in inspector.GetGeometries(frame)
                  if inspector.GetPoseInFrame(g).IsExactlyEqualTo(X_BG)]
        X_WG = query.GetPoseInWorld(gid)
        for poly in local:
            np.testing.assert_allclose(polys[k], poly @ X_WG.rotation().matrix().T
                                       + X_WG.translation(), rtol=0, atol=1e-12)
            k += 1
    assert k == len(polys) and len(drawer.parts) == 15


def test_figure_has_one_panel_per_time_and_the_two_motions_differ(drawer):
    fig = arm_poses.plot_fig_2_13(B_OPT)
    assert len(fig.axes) == 4
    assert [ax.get_title() for ax in fig.axes] == [
        "(a) t = 1 s", "(b) t = 3 s", "(c) t = 5 s", "(d) t = 6 s"]
    traj = seed_trajectory()
    q_opt = traj.evaluate(np.array([3.0]), B=B_OPT)["q"][:, 0]
    q_nom = traj.evaluate(np.array([3.0]))["q"][:, 0]
    gap = np.linalg.norm(drawer.point(q_opt, "right_gripper") - drawer.point(q_nom, "right_gripper"))
    assert gap > 0.1  # m: at t = 3 s the poses are visibly apart
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_png_is_written_atomically_and_deterministically(tmp_path):
    a = arm_poses.write_fig_2_13(tmp_path / "a.png", B_OPT, times=(1.0, 6.0))
    b = arm_poses.write_fig_2_13(tmp_path / "b.png", B_OPT, times=(1.0, 6.0))
    assert a.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert a.read_bytes() == b.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.png"]


@pytest.mark.parametrize("kwargs,match", [
    ({"B_optimal": np.full(7, 1.0)}, "outside the bounds"),
    ({"B_optimal": np.ones(6) * 0.01}, "B_optimal"),
    ({"times": (1.0, -3.0)}, "times must be"),
    ({"times": ()}, "times must be"),
    ({"arm": "middle"}, "unknown arm"),
])
def test_bad_input(kwargs, match):
    args = {"B_optimal": B_OPT} | kwargs
    with pytest.raises(ArmlabInputError, match=match):
        arm_poses.plot_fig_2_13(args.pop("B_optimal"), **args)
