"""The SROS2 policy against the running nodes: each node process (its console script, as a user starts it)
is looked at through the ROS graph (``get_<kind>_names_and_types_by_node``) and compared with what the
shipped config/sros2/policy.xml grants its enclave ``/gnc/<node>``:

* every endpoint the node has must be granted (else an SROS2 deployment would refuse to create it), and
* every endpoint granted must exist on the node (else the policy, or names.ENDPOINTS, grants too much),
  except the ``/parameter_events`` subscription, granted to every node as SROS2's common profile does
  though no node of the suite subscribes to it.

A node whose mismatches are exactly a known, pending change of its owner (``PENDING``) is an xfail naming
them; any other mismatch fails naming the node, the kind and the endpoint.
"""
from __future__ import annotations

import time
from pathlib import Path

import pytest

from spacecraft_gnc.ros import names
from spacecraft_gnc.ros.sros2_policy import GRAPH_KINDS, enclave_path, policy_xml, read_grants

pytestmark = pytest.mark.ros

POLICY = Path(__file__).resolve().parents[2] / "config" / "sros2" / "policy.xml"
SIM_TIME = ["-p", "use_sim_time:=true"]
#: How each node is started (the recorder's output_dir is filled in per test).
STARTS = {
    names.PLANT_NODE: ["-p", "sensors:=true"],      # its sensor topics and /tf_static too
    names.TRACKER_NODE: SIM_TIME,
    names.PLANNER_NODE: SIM_TIME,
    names.SCHEDULE_NODE: SIM_TIME,
    names.RECORDER_NODE: ["-p", "output_dir:={tmp}/bag"],
    names.TRANSFER_NODE: [],
    names.FOXGLOVE_NODE: ["-p", "port:=0"],
    names.ESTIMATOR_NODE: SIM_TIME,
}
#: Granted to every node without it being used (rclpy's own nodes do not subscribe to parameter events).
UNUSED_GRANTS = {("subscribers", names.PARAMETER_EVENTS)}
NOT_GRANTED, NOT_ON_NODE = "on the node, not granted by the policy", "granted by the policy, not on the node"
#: Granted for a configuration the start above does not show: the tracker's feedback is the plant's state,
#: the estimator's (feedback:=estimate) or a dispersed plant's measured state (feedback:=measured), one
#: subscription at a time; the plant's measured state only with a dispersion_seed (which excludes sensors).
OTHER_CONFIGURATION = {names.TRACKER_NODE: {("subscribers", names.absolute(names.STATE_ESTIMATE)),
                                            ("subscribers", names.absolute(names.MEASURED_STATE))},
                       names.PLANT_NODE: {("publishers", names.absolute(names.MEASURED_STATE))}}
#: Mismatches that are another engineer's change in progress: (problem, kind, name) -> why.
PENDING: dict = {}
PENDING_REASON: dict = {}
SETTLE = 1.5     # [s] the graph is read again this long after the node showed what it must have
TIMEOUT = 60.0   # [s] for a node to come up with its endpoints


def test_the_shipped_policy_is_the_one_compared():
    # the e2e comparison reads the shipped file (what a deployment signs): it must be a fresh generation
    assert POLICY.read_text(encoding="utf-8") == policy_xml(), "run `gnc sros2-policy -o config/sros2/policy.xml`"


def graph_of(probe, node: str, namespace: str) -> dict[str, set[str]] | None:
    """``{kind: fully qualified names}`` of ``node`` as the graph shows it; None while it is not there."""
    from rclpy.node import NodeNameNonExistentError
    if (node, namespace) not in probe.get_node_names_and_namespaces():
        return None
    try:
        return {kind: {name for name, _ in getattr(probe, f"get_{kind[:-1]}_names_and_types_by_node")(
            node, namespace)} for kind in GRAPH_KINDS}
    except NodeNameNonExistentError:
        return None


def mismatches(actual: dict[str, set[str]], granted: dict[str, set[str]],
               node: str = "") -> set[tuple[str, str, str]]:
    out = set()
    unused = UNUSED_GRANTS | OTHER_CONFIGURATION.get(node, set())
    for kind in GRAPH_KINDS:
        out |= {(NOT_GRANTED, kind, name) for name in actual[kind] - granted[kind]}
        out |= {(NOT_ON_NODE, kind, name) for name in granted[kind] - actual[kind] if (kind, name) not in unused}
    return out


def text(node: str, problems) -> str:
    return "\n".join(f"{node}: {kind[:-1]} {name}: {what}" for what, kind, name in sorted(problems, key=str))


@pytest.mark.parametrize("node", list(names.ENDPOINTS))
def test_the_node_has_exactly_what_the_policy_grants(node, node_processes, ros_context, tmp_path):
    import rclpy
    granted = read_grants(POLICY.read_text(encoding="utf-8"))[enclave_path(node)]
    pending = PENDING.get(node, set())
    args = [a.replace("{tmp}", str(tmp_path)) for a in STARTS[node]]
    proc = node_processes.start(node, ros_args=args)
    probe = rclpy.create_node("sros2_endpoint_probe", namespace="/sros2_test", context=ros_context)
    try:
        deadline = time.monotonic() + TIMEOUT
        while True:      # until the node shows everything it must have (known pending gaps aside)
            actual = graph_of(probe, node, names.NAMESPACE)
            missing = {p for p in mismatches(actual, granted, node) if p[0] == NOT_ON_NODE} if actual else None
            if actual is not None and not missing - pending:
                break
            assert proc.alive(), f"{node} exited with {proc.popen.returncode}:\n{proc.log_text()[-3000:]}"
            if time.monotonic() > deadline:
                break
            time.sleep(0.2)
        assert actual is not None, f"{node} did not appear in the graph within {TIMEOUT} s:\n{proc.log_text()}"
        time.sleep(SETTLE)   # endpoints made a little later (e.g. at activation) must be seen too
        actual = graph_of(probe, node, names.NAMESPACE)
        assert actual is not None and proc.alive(), f"{node} left the graph:\n{proc.log_text()[-3000:]}"
    finally:
        probe.destroy_node()
    problems = mismatches(actual, granted, node)
    unexpected = problems - pending
    assert not unexpected, "\n" + text(node, unexpected)
    assert proc.stop() == 0, proc.log_text()[-3000:]
    if problems:
        pytest.xfail(f"{PENDING_REASON[node]}:\n{text(node, problems)}")
