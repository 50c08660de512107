"""The transfer node's direct arbiter through ROS (slow: IPOPT solves): Bryson-Ho's transfer with its target
plane rotated to 90 deg, outside the costate models' and the homotopy's reach (the homotopy alone stops near
57 deg), asked of the ``solve_transfer`` action. The node's ``direct_budget`` lets the direct method
(CasADi + IPOPT, orbit_transfer/arbiter.py) supply the extremal within ``solve_timeout``: the feedback shows
the direct stage, the answer converges, re-simulates onto its target, and its message says which extremal
it is and that the direct check agreed."""
from __future__ import annotations

import pytest

from support.transfer_checks import assert_on_target
from test_transfer_action import action_client  # noqa: F401  (the fixture)

pytestmark = [pytest.mark.ros, pytest.mark.slow]
pytest.importorskip("casadi")

BRYSON_HO_90 = dict(final_radius=1.525, thrust=0.1405, mass_flow_rate=-0.07488, inclination=1.5707963267948966)


def test_a_request_beyond_the_homotopy_gets_the_direct_methods_extremal(node_processes, action_client):  # noqa: F811
    from action_msgs.msg import GoalStatus
    node_processes.start("transfer_node", ros_args=["-p", "workers:=1", "-p", "solve_timeout:=900.0",
                                                    "-p", "direct_budget:=600.0"])
    feedback: list = []
    got = action_client.result(action_client.send(BRYSON_HO_90, feedback), timeout=900.0)
    assert got.status == GoalStatus.STATUS_SUCCEEDED
    result = got.result
    print(f"\nBryson-Ho at 90 deg through the service: tf {result.time_of_flight:.9f}, {result.iterations} "
          f"iterates, {len(feedback)} feedback messages; {result.message}")
    assert result.success, result.message
    assert "extremal: minimum" in result.message and "direct check agreed" in result.message
    assert any("direct" in f"{f.stage} {f.detail}" for f in feedback), {f.stage for f in feedback}
    costates = dict(zip(result.costate_names, result.initial_costates))
    assert_on_target(dict(radius=1.525, thrust=0.1405, mdot=-0.07488, inclination_deg=90.0), costates,
                     result.time_of_flight)
