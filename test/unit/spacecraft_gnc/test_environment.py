"""spacecraft_gnc.ros.environment: the client participant profile (a short DDS lease for client processes),
the transport every process uses, stacks on SIGUSR1."""
from __future__ import annotations

import os

import xml.etree.ElementTree as ET

from spacecraft_gnc.ros.environment import CLIENT_PROFILE, PROFILES_VARS, config_path, use_client_lease

NS = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def test_the_client_lease_is_set_for_both_fast_dds_names():
    env = {}
    assert use_client_lease(env)
    assert {env[v] for v in PROFILES_VARS} == {str(config_path(CLIENT_PROFILE))}


def test_a_profile_the_user_set_is_kept():
    env = {PROFILES_VARS[0]: "/somewhere/mine.xml"}
    assert not use_client_lease(env)
    assert env == {PROFILES_VARS[0]: "/somewhere/mine.xml"}


def test_the_profile_is_a_default_participant_with_a_lease_shorter_than_2_s():
    root = ET.parse(config_path(CLIENT_PROFILE)).getroot()
    (participant,) = root.findall("p:participant", NS)
    assert participant.get("is_default_profile") == "true"
    disc = participant.find("p:rtps/p:builtin/p:discovery_config", NS)

    def seconds(tag):
        node = disc.find(f"p:{tag}", NS)
        return int(node.find("p:sec", NS).text) + int(node.find("p:nanosec", NS).text) * 1e-9
    lease, announce = seconds("leaseDuration"), seconds("leaseAnnouncement")
    assert lease < 2.0                 # a SIGKILLed client must be out of the server's graph within 2 s
    assert announce * 3 <= lease       # several announcements per lease: a live but busy client stays


def test_the_lease_is_set_only_inside_the_call():
    """gnc transfer-call run in-process (a test, a script) must not leave the 1-s lease to the participants
    and node processes its caller starts afterwards; a profile the user set stays through and after."""
    from spacecraft_gnc.ros.environment import client_lease
    env = {"OTHER": "x"}
    with client_lease(env) as applied:
        assert applied and {env[v] for v in PROFILES_VARS} == {str(config_path(CLIENT_PROFILE))}
    assert env == {"OTHER": "x"}
    mine = {PROFILES_VARS[0]: "/somewhere/mine.xml"}
    with client_lease(mine) as applied:
        assert not applied
    assert mine == {PROFILES_VARS[0]: "/somewhere/mine.xml"}


def test_nodes_use_fast_dds_over_udp_unless_the_caller_chose_transports(monkeypatch):
    """ros_environment (processes the suite starts) and check_ros_environment (a node or client started by
    hand) set UDPv4 as Fast DDS's transport (ros.environment: no shared memory); a choice already made stays."""
    from spacecraft_gnc.ros.environment import TRANSPORT_VAR, check_ros_environment, ros_environment
    base = {"ROS_DOMAIN_ID": "7", "PATH": "/usr/bin"}
    assert ros_environment(base=base)[TRANSPORT_VAR] == "UDPv4"
    assert ros_environment(base={**base, TRANSPORT_VAR: "SHM"})[TRANSPORT_VAR] == "SHM"
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("ROS_DOMAIN_ID", "7")
    monkeypatch.delenv(TRANSPORT_VAR, raising=False)
    check_ros_environment()
    assert os.environ[TRANSPORT_VAR] == "UDPv4"
    monkeypatch.setenv(TRANSPORT_VAR, "DEFAULT")
    check_ros_environment()
    assert os.environ[TRANSPORT_VAR] == "DEFAULT"
