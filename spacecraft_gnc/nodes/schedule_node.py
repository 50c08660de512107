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
from spacecraft_gnc_msgs.msg import PointingSchedule

from adcs_planner.scenario import load_scenario
from adcs_planner.schedule import load_schedule
from adcs_planner.scheduling import SCHEDULERS, make_schedule

from ..ros import names
from ..ros.conversions import schedule_msg
from ..ros.params import ParamSpec, declare_params
from ..ros.qos import LATCHED
from ..ros.runtime import run_node

PARAMS = (
    ParamSpec("schedule_file", "", "schedule file (YAML/JSON) to publish; empty: build one from scenario_file"),
    ParamSpec("scenario_file", "", "scenario YAML; empty: config/scenario_default.yaml"),
    ParamSpec("scheduler", "heuristic", "heuristic (the paper's) or greedy", choices=SCHEDULERS),
    ParamSpec("republish_period", 0.0, "republish every this many seconds; 0: once", low=0.0, high=3600.0),
)


class ScheduleNode(Node):
    def __init__(self):
        super().__init__("schedule_node")
        p = declare_params(self, PARAMS)
        t0 = time.monotonic()
        if p["schedule_file"]:
            self.schedule = load_schedule(p["schedule_file"])
        else:
            self.schedule = make_schedule(load_scenario(p["scenario_file"] or None), p["scheduler"])[0]
        self.pub = self.create_publisher(PointingSchedule, names.SCHEDULE, LATCHED)
        self._publish()
        self.get_logger().info(
            f"published schedule {self.schedule.schedule_id!r}: {len(self.schedule.targets)} targets, "
            f"horizon {self.schedule.horizon} s, K = {self.schedule.K} (built in {time.monotonic() - t0:.1f} s)")
        if p["republish_period"] > 0:
            self.create_timer(p["republish_period"], self._publish)

    def _publish(self) -> None:
        self.pub.publish(schedule_msg(self.schedule, time.time()))


def main(args=None) -> int:
    return run_node(ScheduleNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
