"""An in-process client of the suite's ROS contract: parameters through the SetParameters/GetParameters
services (what ``ros2 param set/get`` call), lifecycle transitions, /diagnostics, and the loop's topics,
all in the default namespace."""
from __future__ import annotations

import time

from support.ros_helpers import spin_until


class ContractClient:
    def __init__(self, context, name: str = "contract_client"):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.event_handler import SubscriptionEventCallbacks
        from rclpy.qos import QoSProfile
        from spacecraft_gnc_msgs.msg import GyrostatState, PlantStatus, ReferenceTrajectory, RotorTorque
        from spacecraft_gnc.ros import names
        from spacecraft_gnc.ros.qos import LATCHED, STATUS, STREAM
        self.names = names
        self.node = rclpy.create_node(name, namespace=names.NAMESPACE, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.states, self.torques, self.plant_status, self.health = [], [], [], {}
        # the client is no peer in the lock-step: a fast loop can run thousands of steps ahead of its Python
        # callbacks, so its history holds a whole run (STREAM's 1000 would drop the oldest: a false gap)
        whole_run = QoSProfile(history=STREAM.history, depth=100_000, reliability=STREAM.reliability,
                               durability=STREAM.durability, liveliness=STREAM.liveliness,
                               liveliness_lease_duration=STREAM.liveliness_lease_duration)
        self.state_matches = 0          # state publishers ever matched (DDS total count: a restart adds one)
        self.node.create_subscription(GyrostatState, names.STATE, self.states.append, whole_run,
                                      event_callbacks=SubscriptionEventCallbacks(matched=self._on_state_matched))
        self.node.create_subscription(RotorTorque, names.TORQUE, self.torques.append, whole_run)
        self.node.create_subscription(PlantStatus, names.PLANT_STATUS, self.plant_status.append, LATCHED)
        self.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS, self._on_diagnostics, STATUS)
        self.ref_pub = self.node.create_publisher(ReferenceTrajectory, names.REFERENCE, LATCHED)

    def _on_state_matched(self, status) -> None:
        self.state_matches = int(status.total_count)

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            self.health[status.name] = (status.level, status.message, {kv.key: kv.value for kv in status.values})

    def values(self, node_name: str) -> dict:
        return self.health.get(self.names.absolute(node_name), (None, "", {}))[2]

    def spin_until(self, predicate, timeout=60.0, what="condition"):
        spin_until(self.executor, predicate, timeout, what)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def _call(self, srv_type, service: str, request, timeout: float = 30.0):
        client = self.node.create_client(srv_type, service)
        try:
            self.spin_until(client.service_is_ready, timeout, f"service {service}")
            future = client.call_async(request)
            self.spin_until(future.done, timeout, f"an answer from {service}")
            return future.result()
        finally:
            self.node.destroy_client(client)

    def set_parameter(self, node_name: str, name: str, value):
        """SetParameters on ``node_name`` (one parameter): the rcl_interfaces SetParametersResult."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        return self._call(SetParameters, f"{self.names.absolute(node_name)}/set_parameters", request).results[0]

    def get_parameter(self, node_name: str, name: str):
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        result = self._call(GetParameters, f"{self.names.absolute(node_name)}/get_parameters",
                            GetParameters.Request(names=[name]))
        return parameter_value_to_python(result.values[0])

    def lifecycle(self, node_name: str):
        from spacecraft_gnc.ros.lifecycle_client import LifecycleClient
        return LifecycleClient(self.node, self.executor, self.names.absolute(node_name))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
