"""Drake's error-controlled step rejection and the caches our LeafSystems read.

Drake 1.51's ``IntegratorBase::StepOnceErrorControlledAtMost`` restores the state
after a rejected step through a long-lived reference (``xc.SetFromVector(xc0_save_)``)
without a continuous-state change notification. On the retried step's first stage,
every cache entry that depends on the continuous state but not on time (the
MultibodyPlant's state output, a LeafSystem output declared on ``xc_ticket``) still
holds the rejected trial's last-stage value. The first test pins that behaviour, so
that it fails (and the workaround can be revisited) once Drake fixes it. The second
shows why :class:`~armlab.controllers.local_observer.LocalMomentumObserver` reads its
residual through its own cached output: a residual recomputed from the fresh xi and
the stale plant state is inconsistent, and the robust loop then drifted 7e-6 rad off a
tight-accuracy reference (0.3 % of its tracking error); read consistently it agrees
to 1e-6.
"""

import numpy as np
import pytest
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource

from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.simulation.delay import simulate_delay
from armlab.paths.pick_place import PickPlacePath
from armlab.models.two_link import make_two_link_plant


class _StateWatcher(LeafSystem):
    """A continuous-state system that records, at each derivative evaluation, how far
    the plant state on its input is from the plant's state in the root context."""

    def __init__(self, n, truth):
        super().__init__()
        self._x = self.DeclareVectorInputPort("state", 2 * n)
        self.DeclareContinuousState(1)
        self._truth = truth
        self.gaps = []

    def DoCalcTimeDerivatives(self, context, derivatives):
        seen = self._x.Eval(context)
        self.gaps.append(float(np.abs(seen - self._truth()).max()))
        derivatives.get_mutable_vector().SetFromVector([float(seen @ seen)])


def _stale_evaluations(accuracy):
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", make_two_link_plant())
    n = plant.num_positions()
    holder = {}
    watcher = builder.AddSystem(_StateWatcher(n, lambda: plant.GetPositionsAndVelocities(
        plant.GetMyContextFromRoot(holder["root"]))))
    torque = builder.AddSystem(ConstantVectorSource(np.zeros(n)))
    builder.Connect(torque.get_output_port(), plant.get_actuation_input_port())
    builder.Connect(plant.get_state_output_port(), watcher.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = holder["root"] = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root), [1.2, -0.7])
    ResetIntegratorFromFlags(simulator, "runge_kutta5", 0.1)
    simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    simulator.AdvanceTo(1.0)
    rejected = simulator.get_integrator().get_num_step_shrinkages_from_error_control()
    return rejected, np.array(watcher.gaps)


def test_drake_retries_a_rejected_step_on_stale_state_caches():
    rejected, gaps = _stale_evaluations(1e-8)
    assert rejected > 0  # the set-up must make the integrator reject steps
    # one stale first stage per rejection, of the size of a trial step's motion
    assert np.count_nonzero(gaps > 1e-12) == rejected
    assert gaps.max() > 1e-3


@pytest.mark.parametrize("design", ["robust", "seed"])
def test_robust_loop_agrees_with_a_tight_accuracy_reference(design):
    path = PickPlacePath()
    case = DelayConfig.of(1.0, design=design)
    def tracking(run):
        m = run.t >= 4.0
        return np.abs(run.x[m, :7] - run.q_des[m]).max()

    default = simulate_delay(make_delay_diagram(case, path), path.duration)
    tight = simulate_delay(make_delay_diagram(case, path), path.duration,
                           integrator="runge_kutta5", accuracy=1e-10)
    np.testing.assert_allclose(tracking(default), tracking(tight), rtol=0, atol=1e-6)
