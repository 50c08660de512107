# tf2_msgs/msg/TFMessage only, built from the upstream definition (ros2/geometry2, jazzy,
# tf2_msgs/msg/TFMessage.msg) because tf2_msgs is not among the PyPI wheels. Same package and type name
# and the same rosidl step as the real package, so its RIHS01 type hash is the real one and /tf from the
# plant and tracker matches tf2 listeners, RViz and Foxglove of a normal ROS 2 Jazzy install.
# The upstream package's TF2Error, FrameGraph and LookupTransform are not built (nothing here uses them).
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
