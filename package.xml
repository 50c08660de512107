<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>spacecraft_gnc</name>
  <version>0.1.0</version>
  <description>Onboard spacecraft guidance and control: a PTR (sequential convex programming) attitude
    planner for pointing schedules, a time-varying LQR tracker against a gyrostat plant with perturbed
    inertia, a minimum-time low-thrust orbit-transfer service, a rosbag2 (MCAP) recorder and the gnc CLI.</description>
  <maintainer email="maintainers@users.noreply.github.com">spacecraft_gnc maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <depend>spacecraft_gnc_msgs</depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- pip-only dependencies (rosdep pip keys); pinned in requirements.txt -->
  <exec_depend>python3-clarabel-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>

  <exec_depend>python3-dask-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- independent checks in the tests (requirements-dev.txt): cvxpy, python-control, CasADi -->
  <test_depend>python3-cvxpy-pip</test_depend>
  <test_depend>python3-control-pip</test_depend>
  <test_depend>python3-casadi-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
