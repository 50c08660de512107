"""schedule_node: publishes a pointing schedule (latched) from a schedule file or a scenario.

With ``schedule_file`` set it publishes that file (YAML or JSON, adcs_planner.schedule). Otherwise it
builds the schedule from ``scenario_file`` (default config/scenario_default.yaml) with the chosen
``scheduler`` (heuristic: the paper's; greedy: the slew-estimator scheduler). Latched QoS: a planner that
starts (or restarts) later still gets it. ``republish_period`` > 0 publishes it again periodically
(new stamp, same schedule id).
"""
from __future__ import annotations

import time

from rclpy.node import Node

from spacecraft_gnc.ros import names
from spacecraft_gnc.ros.conversions import schedule_msg
from spacecraft_gnc.ros.qos import LATCHED
from spacecraft_gnc.ros.params import declare
from spacecraft_gnc.ros.runtime import run_node

def build_schedule(schedule_file: str = "", scenario_file: str = "", scheduler: str = "heuristic"):
    """The schedule the node publishes: the file's, or the scenario's with the named scheduler."""
    if schedule_file:
        from adcs_planner.schedule import load_schedule
        return load_schedule(schedule_file)
    from adcs_planner.scenario import load_scenario
    from adcs_planner.scheduling import make_schedule
    return make_schedule(load_scenario(scenario_file or None), scheduler)[0]


class ScheduleNode(Node):
    def __init__(self):
        super().__init__("schedule_node")
        from spacecraft_gnc_msgs.msg import PointingSchedule
        schedule_file = declare(self, "schedule_file", "", "schedule file (YAML/JSON) to publish; "
                                "empty: build one from scenario_file")
        scenario_file = declare(self, "scenario_file", "", "scenario YAML; empty: config/scenario_default.yaml")
        scheduler = declare(self, "scheduler", "heuristic", "heuristic (the paper's) or greedy")
        period = declare(self, "republish_period", 0.0, "republish every this many seconds; 0: once",
                         low=0.0, high=3600.0)
        t0 = time.monotonic()
        self.schedule = build_schedule(schedule_file, scenario_file, scheduler)
        self.pub = self.create_publisher(PointingSchedule, names.SCHEDULE, LATCHED)
        self._publish()
        self.get_logger().info(
            f"published schedule {self.schedule.schedule_id!r}: {len(self.schedule.targets)} targets, "
            f"horizon {self.schedule.horizon} s, K = {self.schedule.K} (built in {time.monotonic() - t0:.1f} s)")
        if period > 0:
            self.create_timer(period, self._publish)

    def _publish(self) -> None:
        self.pub.publish(schedule_msg(self.schedule, time.time()))


def main(args=None) -> int:
    return run_node(ScheduleNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
