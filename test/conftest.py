"""Test harness: every test session runs confined to loopback in a domain of its own.

* ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a ``ROS_DOMAIN_ID`` reserved with the installed
  ``domain_coordinator`` for the whole session (so parallel sessions on one machine never meet), set
  before anything imports rclpy.
* ``ros_context``: an rclpy Context of the test's own, shut down after it.
* ``node_processes``: starts node processes (console scripts, as a user would) and always reaps them by PID.
* Hypothesis is derandomized (profile ``gnc``): every property test is seeded and reproducible.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the source tree, for bench/ and scripts
sys.path.insert(0, str(Path(__file__).resolve().parent))      # test/, for the shared ``support`` helpers

from spacecraft_gnc.ros.environment import apply_ros_environment  # noqa: E402  (ROS-free)

# Hypothesis runs seeded and reproducible everywhere (derandomized: the same examples on every run and
# machine; no example database). HYPOTHESIS_PROFILE=explore draws fresh random examples instead.
from hypothesis import settings as _hypothesis_settings  # noqa: E402

_hypothesis_settings.register_profile("gnc", derandomize=True, database=None, deadline=None)
_hypothesis_settings.register_profile("explore", derandomize=False, database=None, deadline=None)
_hypothesis_settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "gnc"))

_domain_ctx = None
DOMAIN_ID: int | None = None


def pytest_configure(config):
    global _domain_ctx, DOMAIN_ID
    import domain_coordinator
    _domain_ctx = domain_coordinator.domain_id()
    DOMAIN_ID = _domain_ctx.__enter__()
    apply_ros_environment(DOMAIN_ID)


def pytest_unconfigure(config):
    if _domain_ctx is not None:
        _domain_ctx.__exit__(None, None, None)


def slow_enabled() -> bool:
    """The one slow gate: slow tests run unless GNC_SLOW is 0/false/no/off (``make test`` runs them all)."""
    return os.environ.get("GNC_SLOW", "1").strip().lower() not in ("0", "false", "no", "off", "")


def campaign_enabled() -> bool:
    """Campaigns (hours on 2 cores, beyond CI's 90 minutes) run only with GNC_CAMPAIGN=1."""
    return os.environ.get("GNC_CAMPAIGN", "0").strip().lower() in ("1", "true", "yes", "on")


def pytest_collection_modifyitems(config, items):
    slow = pytest.mark.skip(reason="slow (minutes): GNC_SLOW=0 leaves it out")
    campaign = pytest.mark.skip(reason="a campaign (hours): GNC_CAMPAIGN=1 runs it")
    for item in items:
        if "campaign" in item.keywords and not campaign_enabled():
            item.add_marker(campaign)
        elif "slow" in item.keywords and not slow_enabled():
            item.add_marker(slow)


def pytest_report_header(config):
    return (f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')} "
            f"slow tests {'on' if slow_enabled() else 'off (GNC_SLOW=0)'}, "
            f"campaigns {'on' if campaign_enabled() else 'off (GNC_CAMPAIGN=1 runs them)'}")


@pytest.fixture(scope="session")
def domain_id() -> int:
    return DOMAIN_ID


# --- what several test files build, built once per session -------------------------------------------------

@pytest.fixture(scope="session")
def sc():
    """The Table 1 spacecraft (the design model)."""
    from adcs_planner.spacecraft import default_spacecraft
    return default_spacecraft()


@pytest.fixture(scope="session")
def scenario():
    """The default 600-s, 165-target scenario (config/scenario_default.yaml)."""
    from adcs_planner.scenario import load_scenario
    return load_scenario()


@pytest.fixture(scope="session")
def pointing_table(scenario):
    """Target attitudes and access of every ground point at every node of the default scenario."""
    from adcs_planner.scheduling import PointingTable
    return PointingTable.build(scenario)


@pytest.fixture(scope="session")
def heuristic_schedule_601(pointing_table):
    """The paper's heuristic schedule of the default scenario (601 nodes)."""
    from adcs_planner.scheduling import heuristic_schedule
    return heuristic_schedule(pointing_table)


@pytest.fixture(scope="session")
def pointing_solution(heuristic_schedule_601, sc):
    """The 601-node minimum-effort pointing solution of that schedule (Table 4), solved once."""
    from adcs_planner.pointing import solve_pointing
    return solve_pointing(heuristic_schedule_601, sc)


@pytest.fixture
def ros_context():
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        context.try_shutdown()


@pytest.fixture
def live_node(ros_context):
    """``make(name, procs=())``: a :class:`support.live_node.LiveNode` in the test's context whose waits
    check that ``procs`` (node processes) are alive; closed after the test."""
    from support.live_node import LiveNode
    made = []

    def make(name, procs=()):
        made.append(LiveNode(ros_context, name, procs))
        return made[-1]
    yield make
    for live in made:
        live.close()


@pytest.fixture
def node_processes(domain_id, tmp_path):
    from spacecraft_gnc.ros.processes import ProcessGroup
    group = ProcessGroup(domain_id, log_dir=tmp_path / "logs")
    try:
        yield group
    finally:
        group.stop_all()
        for p in group.processes:
            assert not p.alive(), f"{p.name} (pid {p.pid}) was not reaped"
