"""The SROS2 policy generator (spacecraft_gnc/ros/sros2_policy.py) and ``gnc sros2-policy``: the shipped
config/sros2/policy.xml is a fresh generation (so it never goes stale), the XML has the sros2 policy shape
(policy 0.2.0 > enclaves > enclave[path] > profiles > profile[ns, node] > topics/services/actions with
ALLOW rules), one enclave per node of names.ENDPOINTS, and each enclave grants exactly the table's row
plus what every rclpy node (and a lifecycle node) has. No ROS here."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from spacecraft_gnc.cli import main
from spacecraft_gnc.ros import names
from spacecraft_gnc.ros.sros2_policy import (
    LIFECYCLE_SERVICES, LIFECYCLE_TOPICS, PARAMETER_SERVICES, enclave_path, node_profile, policy_xml,
    read_grants, resolve, table_endpoints)

SHIPPED = Path(__file__).resolve().parents[3] / "config" / "sros2" / "policy.xml"
RULE_ATTRIBUTES = {"topics": ("topic", {"publish", "subscribe"}), "services": ("service", {"reply", "request"}),
                   "actions": ("action", {"call", "execute"})}


def test_the_shipped_policy_is_a_fresh_generation():
    assert SHIPPED.is_file(), f"{SHIPPED} missing: run `gnc sros2-policy --output config/sros2/policy.xml`"
    assert SHIPPED.read_text(encoding="utf-8") == policy_xml(), (
        f"{SHIPPED} is stale (names.py changed): run `gnc sros2-policy --output config/sros2/policy.xml`")


def check_shape(root: ET.Element) -> None:
    """The element tree the sros2 policy schema allows (as far as this generator writes it)."""
    assert root.tag == "policy" and root.attrib == {"version": "0.2.0"}
    assert [c.tag for c in root] == ["enclaves"]
    for enclave in root.find("enclaves"):
        assert enclave.tag == "enclave" and set(enclave.attrib) == {"path"}
        assert [c.tag for c in enclave] == ["profiles"]
        for profile in enclave.find("profiles"):
            assert profile.tag == "profile" and set(profile.attrib) == {"ns", "node"}
            for group in profile:
                item, rules = RULE_ATTRIBUTES[group.tag]
                assert group.attrib and set(group.attrib) <= rules and set(group.attrib.values()) == {"ALLOW"}
                assert len(group) >= 1 and all(i.tag == item and i.text and i.text.strip() == i.text
                                               for i in group)


def test_well_formed_one_enclave_per_node_of_the_table():
    root = ET.fromstring(SHIPPED.read_text(encoding="utf-8"))
    check_shape(root)
    enclaves = root.findall("enclaves/enclave")
    assert [e.get("path") for e in enclaves] == [f"/gnc/{n}" for n in names.ENDPOINTS]
    for enclave, node in zip(enclaves, names.ENDPOINTS):
        (profile,) = enclave.findall("profiles/profile")
        assert profile.attrib == {"ns": "/gnc", "node": node}


def written(profile: ET.Element, group: str, rule: str) -> list[str]:
    return [i.text for g in profile.findall(group) if g.get(rule) == "ALLOW" for i in g]


@pytest.mark.parametrize("node", list(names.ENDPOINTS))
def test_each_node_gets_exactly_its_row_plus_what_every_node_needs(node):
    root = ET.fromstring(policy_xml())
    (profile,) = root.findall(f"enclaves/enclave[@path='/gnc/{node}']/profiles/profile")
    row = names.ENDPOINTS[node]
    lifecycle = node in names.LIFECYCLE_NODES
    assert written(profile, "topics", "publish") == [
        *row.get("publishes", ()), "/rosout", "/parameter_events", "~/alive", *(LIFECYCLE_TOPICS if lifecycle else ())]
    watched = [f"{n}/alive" for n in names.ALIVE_WATCHERS.get(node, ())]
    assert written(profile, "topics", "subscribe") == [*row.get("subscribes", ()), "/parameter_events", *watched]
    assert written(profile, "services", "reply") == [
        *row.get("serves", ()), *PARAMETER_SERVICES, *(LIFECYCLE_SERVICES if lifecycle else ())]
    assert written(profile, "services", "request") == list(row.get("calls", ()))
    assert written(profile, "actions", "execute") == list(row.get("executes", ()))
    assert written(profile, "actions", "call") == list(row.get("sends", ()))
    # global names absolute, the suite's relative, the node's own under ~/
    global_names = {names.CLOCK, names.DIAGNOSTICS, names.ROSOUT, names.PARAMETER_EVENTS, names.TF,
                    names.TF_STATIC}
    for name in written(profile, "topics", "publish") + written(profile, "topics", "subscribe"):
        if not name.startswith("~/"):
            assert name.startswith("/") == (name in global_names), name


def test_names_resolve_as_sros2_resolves_them():
    assert resolve("state", "/gnc", "plant_node") == "/gnc/state"
    assert resolve("~/get_state", "/gnc", "plant_node") == "/gnc/plant_node/get_state"
    assert resolve("/clock", "/gnc", "plant_node") == "/clock"
    assert resolve("state", "/", "plant_node") == "/state"
    assert resolve("~/get_state", "/", "plant_node") == "/plant_node/get_state"
    grants = read_grants(policy_xml())["/gnc/plant_node"]
    assert "/gnc/state" in grants["publishers"] and "/clock" in grants["publishers"]
    assert "/gnc/plant_node/transition_event" in grants["publishers"]
    assert "/gnc/plant_node/change_state" in grants["services"] and not grants["clients"]
    assert grants["subscribers"] == {"/gnc/reference_trajectory", "/gnc/torque_command", "/gnc/wheel_status",
                                     "/parameter_events", "/gnc/schedule_node/alive", "/gnc/transfer_node/alive",
                                     "/gnc/recorder_node/alive", "/gnc/estimator_node/alive"}
    assert "/gnc/plant_node/alive" in grants["publishers"]


def test_another_namespace_moves_enclaves_and_profiles_not_the_global_names():
    root = ET.fromstring(policy_xml("/sat1"))
    check_shape(root)
    assert [e.get("path") for e in root.findall("enclaves/enclave")] == [f"/sat1/{n}" for n in names.ENDPOINTS]
    assert {p.get("ns") for p in root.iter("profile")} == {"/sat1"}
    grants = read_grants(policy_xml("/sat1"))["/sat1/tracker_node"]
    assert {"/sat1/torque_command", "/diagnostics", "/rosout"} <= grants["publishers"]
    assert {"/sat1/state", "/clock"} <= grants["subscribers"]
    assert "/sat1/tracker_node/set_parameters" in grants["services"]
    assert enclave_path("plant_node", "/fleet/sat1") == "/fleet/sat1/plant_node"
    assert enclave_path("plant_node", "/") == "/plant_node"


@pytest.mark.parametrize("namespace", ["sat1", "/sat1/", "//sat1", "/1sat", "/sat-1", "", None])
def test_a_bad_namespace_is_refused_naming_it(namespace):
    with pytest.raises(ValueError, match="namespace"):
        policy_xml(namespace)


def test_a_key_the_generator_does_not_know_is_refused_not_dropped():
    with pytest.raises(ValueError, match=r"ENDPOINTS\['x'\]: unknown key\(s\) \['publish'\]"):
        policy_xml(endpoints={"x": {"publish": ("state",)}}, lifecycle_nodes=())
    with pytest.raises(ValueError, match="bad name '~/private'"):
        node_profile("x", endpoints={"x": {"publishes": ("~/private",)}}, lifecycle_nodes=())


def test_actions_and_calls_are_written_and_read_back_as_rcl_makes_them():
    table = {"a": {"executes": ("dock",), "calls": ("solve_transfer",)}, "b": {"sends": ("/fleet/dock",)}}
    text = policy_xml(endpoints=table, lifecycle_nodes=("a",))
    check_shape(ET.fromstring(text))
    grants = read_grants(text)
    a, b = grants["/gnc/a"], grants["/gnc/b"]
    assert {"/gnc/dock/_action/send_goal", "/gnc/dock/_action/cancel_goal", "/gnc/dock/_action/get_result",
            "/gnc/a/change_state"} <= a["services"]
    assert {"/gnc/dock/_action/feedback", "/gnc/dock/_action/status"} <= a["publishers"]
    assert a["clients"] == {"/gnc/solve_transfer"}
    assert b["clients"] == {"/fleet/dock/_action/send_goal", "/fleet/dock/_action/cancel_goal",
                            "/fleet/dock/_action/get_result"}
    assert {"/fleet/dock/_action/feedback", "/fleet/dock/_action/status"} <= b["subscribers"]
    assert "/gnc/b/change_state" not in b["services"]
    assert table_endpoints("a", endpoints=table)["services"] == {
        "/gnc/dock/_action/send_goal", "/gnc/dock/_action/cancel_goal", "/gnc/dock/_action/get_result"}


def test_table_endpoints_are_the_rows_fully_qualified():
    tracker = table_endpoints("tracker_node")
    assert tracker["publishers"] == {"/gnc/torque_command", "/gnc/tracking_error", "/diagnostics",
                                     "/gnc/reference_sample", "/gnc/reference_pose", "/gnc/line_of_sight", "/tf",
                                     "/gnc/tracker_design"}
    assert tracker["subscribers"] == {"/gnc/reference_trajectory", "/gnc/state", "/gnc/state_estimate",
                                      "/gnc/measured_state", "/gnc/wheel_status", "/clock"}
    assert not tracker["services"] and not tracker["clients"]
    assert table_endpoints("planner_node", "/sat1")["services"] == {"/sat1/estimate_slew"}


def test_read_grants_refuses_what_is_not_a_policy():
    with pytest.raises(ValueError, match="not well-formed"):
        read_grants("<policy version='0.2.0'><enclaves>")
    with pytest.raises(ValueError, match="root must be"):
        read_grants("<permissions/>")


def test_the_verb_writes_stdout_or_a_file(tmp_path, capsys):
    assert main(["sros2-policy"]) == 0
    assert capsys.readouterr().out == policy_xml()
    out = tmp_path / "p.xml"
    assert main(["sros2-policy", "--namespace", "/sat1", "--output", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == policy_xml("/sat1")
    assert f"{len(names.ENDPOINTS)} enclaves under /sat1" in capsys.readouterr().out


def test_the_verb_refuses_a_bad_namespace_or_path_in_one_line(tmp_path, capsys):
    assert main(["sros2-policy", "--namespace", "sat1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gnc sros2-policy: namespace: must start with '/'") and err.count("\n") == 1
    assert main(["sros2-policy", "--output", str(tmp_path / "missing" / "p.xml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gnc sros2-policy: ") and "p.xml" in err and "Traceback" not in err
