"""plant_node with ``backend:=basilisk``: the same lock-step closed loop through ROS, flown by Basilisk's hub
and reaction wheels, equals the built-in plant's in-process simulation to 1e-9 (the nominal, physical
inertia: Basilisk refuses eq. 76's J~, and the node says so naming the parameter)."""
from __future__ import annotations

import os

import numpy as np
import pytest

from test_nodes_loop import _collect_loop

pytestmark = pytest.mark.ros
if os.environ.get("GNC_REQUIRE_BASILISK"):          # CI: a missing Basilisk is a failure, not a skip
    import Basilisk  # noqa: F401
else:
    pytest.importorskip("Basilisk", reason="Basilisk is an extra: make setup-basilisk (CI installs it)")


def test_basilisk_backend_loop_equals_the_builtin_plant(ros_context, node_processes):
    from adcs_planner.spacecraft import default_spacecraft
    from adcs_tracker.lqr import design_tracker
    from adcs_tracker.simulate import simulate
    from adcs_tracker.synthetic import synthetic_reference
    sc = default_spacecraft()
    reference = synthetic_reference("smooth", T=20.0, h=1.0, seed=3)
    reference.report.converged = True
    node_processes.start("plant_node", ros_args=["-p", "backend:=basilisk", "-p", "inertia:=nominal",
                                                 "-p", "command_timeout:=30.0"])
    node_processes.start("tracker_node", ros_args=["-p", "dt:=0.1"])
    states, torques, status = _collect_loop(ros_context, reference)
    gains = design_tracker(reference, sc, dt=0.1)
    expected = simulate(gains, closed_loop=True, plant_spacecraft=sc)          # the built-in plant, nominal J
    assert status.steps == gains.N and status.missing == 0
    got = np.array([states[k] for k in range(gains.N + 1)])
    assert np.max(np.abs(got - expected.x)) <= 1e-9


def test_basilisk_backend_refuses_the_papers_perturbed_inertia(node_processes):
    proc = node_processes.start("plant_node", ros_args=["-p", "backend:=basilisk"])    # inertia: perturbed
    assert proc.popen.wait(60) == 2, proc.log_text()
    assert "parameter inertia: perturbed:" in proc.log_text() and "triangle inequality" in proc.log_text()
