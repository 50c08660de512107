"""The installed layout is what `colcon build` + `ros2 run` expect, and the cores are ROS-free."""
from __future__ import annotations

import os
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

TOP = Path(__file__).resolve().parents[3]
PREFIX = Path(sys.prefix)
EXECUTABLES = runpy.run_path(str(TOP / "setup.py"), run_name="layout_test")["EXECUTABLES"]


@pytest.mark.parametrize("exe", sorted(EXECUTABLES))
def test_ros2_run_entry_exists_and_is_executable(exe):
    path = PREFIX / "lib" / "spacecraft_gnc" / exe
    assert path.is_file(), f"missing {path} (ros2 run spacecraft_gnc {exe} looks there)"
    assert os.access(path, os.X_OK), f"{path} is not executable"
    module = EXECUTABLES[exe].split(":")[0]
    assert f"from {module} import" in path.read_text()


@pytest.mark.parametrize("exe", sorted(EXECUTABLES))
def test_console_script_exists(exe):
    path = PREFIX / "bin" / exe
    assert path.is_file() and os.access(path, os.X_OK), f"console script {exe} missing from {path.parent}"


def test_ament_index_lists_both_packages():
    # The lookup `ros2 run` does: package prefix from the ament index, then lib/<pkg>/<exe>.
    from ament_index_python.packages import get_package_prefix, get_package_share_directory, get_packages_with_prefixes
    packages = get_packages_with_prefixes()
    assert "spacecraft_gnc" in packages and "spacecraft_gnc_msgs" in packages
    prefix = Path(get_package_prefix("spacecraft_gnc"))
    assert (prefix / "lib" / "spacecraft_gnc" / "gnc").is_file()
    share = Path(get_package_share_directory("spacecraft_gnc"))
    assert (share / "package.xml").read_text() == (TOP / "package.xml").read_text()
    msgs_share = Path(get_package_share_directory("spacecraft_gnc_msgs"))
    assert (msgs_share / "msg" / "PointingSchedule.msg").is_file()


def test_package_manifests_parse_with_catkin_pkg():
    from catkin_pkg.package import parse_package
    gnc = parse_package(str(TOP / "package.xml"))
    msgs = parse_package(str(TOP / "msg_defs" / "package.xml"))
    assert gnc.package_format == 3 and msgs.package_format == 3
    assert "spacecraft_gnc_msgs" in {d.name for d in gnc.build_depends + gnc.exec_depends}
    assert gnc.get_build_type() == "ament_python" and msgs.get_build_type() == "ament_cmake"
    assert "python3-pytest" in {d.name for d in gnc.test_depends}


def test_cores_import_without_rclpy():
    code = ("import sys, adcs_planner, adcs_tracker, orbit_transfer, spacecraft_gnc.cli;"
            "import pkgutil, importlib\n"
            "for pkg in (adcs_planner, adcs_tracker, orbit_transfer):\n"
            "    for m in pkgutil.iter_modules(pkg.__path__):\n"
            "        if not m.name.endswith('_node'):\n"
            "            importlib.import_module(pkg.__name__ + '.' + m.name)\n"
            "bad = [m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.')]\n"
            "assert not bad, bad\n")
    env = {**os.environ, "PYTHONPATH": str(TOP)}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=TOP)


def test_gnc_help_lists_subcommands():
    out = subprocess.run([str(PREFIX / "bin" / "gnc"), "--help"], capture_output=True, text=True, check=True)
    assert "usage: gnc" in out.stdout


@pytest.mark.parametrize("exe", sorted(e for e in EXECUTABLES if e.endswith("_node")))
def test_node_modules_are_ros_adapters(exe):
    # each node module is the ROS adapter: it imports rclpy (some lazily, inside main), and it imports
    import ast
    import importlib.util
    module = EXECUTABLES[exe].split(":")[0]
    spec = importlib.util.find_spec(module)
    tree = ast.parse(Path(spec.origin).read_text())
    imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert "rclpy" in imported, f"{module} does not use rclpy"
    code = f"import importlib; m = importlib.import_module({module!r}); assert callable(m.main)"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=TOP)
