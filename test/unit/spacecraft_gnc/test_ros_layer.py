"""The ROS layer's rules, read from the source with ``ast`` (no rclpy): one table of names, QoS profiles
built in one module, every node in one shape; and the ROS-free helpers of the layer (command lines, new
bag directories)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from spacecraft_gnc import bag as B
from spacecraft_gnc.ros.names import PLANT_STATUS, RUN_TOPICS, TOPIC_TYPES
from spacecraft_gnc.ros.processes import ros_args

PKG = Path(__file__).resolve().parents[3] / "spacecraft_gnc"
MODULES = sorted(p for p in PKG.rglob("*.py"))
NODES = sorted((PKG / "nodes").glob("*_node.py"))


def _rel(path: Path) -> str:
    return path.relative_to(PKG).as_posix()


def _code_strings(path: Path):
    """(line, text) of every string constant in ``path`` that is not a docstring."""
    tree = ast.parse(path.read_text(), str(path))
    docs = {id(n.body[0].value) for n in ast.walk(tree)
            if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and n.body and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
    for n in ast.walk(tree):
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs:
            yield n.lineno, n.value


def test_topic_and_service_names_come_from_the_one_table():
    hits = [f"{_rel(p)}:{line}: {text!r}" for p in MODULES if _rel(p) != "ros/names.py"
            for line, text in _code_strings(p) if text.startswith("/gnc/") or text.startswith("/clock")]
    assert hits == [], "use spacecraft_gnc.ros.names:\n" + "\n".join(hits)


def test_qos_profiles_are_built_in_ros_qos_only():
    hits = [f"{_rel(p)}:{n.lineno}" for p in MODULES if _rel(p) != "ros/qos.py"
            for n in ast.walk(ast.parse(p.read_text())) if isinstance(n, ast.Call)
            and getattr(n.func, "id", getattr(n.func, "attr", None)) == "QoSProfile"]
    assert hits == [], "build QoS profiles in spacecraft_gnc/ros/qos.py:\n" + "\n".join(hits)


@pytest.mark.parametrize("path", NODES, ids=lambda p: p.stem)
def test_every_node_has_the_same_shape(path):
    """A table of ParamSpec declared through ros.params (no declare_parameter of its own), and main runs
    the node through ros.runtime.run_node."""
    tree = ast.parse(path.read_text())
    tables = [n.value for n in tree.body if isinstance(n, ast.Assign) and isinstance(n.value, ast.Tuple)
              and n.value.elts and all(isinstance(e, ast.Call) and getattr(e.func, "id", None) == "ParamSpec"
                                       for e in n.value.elts)]
    assert len(tables) == 1, "one module-level tuple of ParamSpec"
    calls = {getattr(n.func, "id", getattr(n.func, "attr", None))
             for n in ast.walk(tree) if isinstance(n, ast.Call)}
    assert "declare_params" in calls and "declare_parameter" not in calls
    main = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "main")
    assert any(isinstance(n, ast.Call) and getattr(n.func, "id", None) == "run_node" for n in ast.walk(main))


def test_names_table():
    assert set(TOPIC_TYPES) <= set(RUN_TOPICS) | {PLANT_STATUS}
    assert all(t.count("/") == 2 for t in TOPIC_TYPES.values())


def test_ros_args():
    assert ros_args() == []
    assert ros_args("p.yaml", dt=0.1, flag=True, off=False, topics=["/a", "/b"], n=3, path=Path("/x/y")) == [
        "--params-file", "p.yaml", "-p", "dt:=0.1", "-p", "flag:=true", "-p", "off:=false",
        "-p", "topics:=['/a', '/b']", "-p", "n:=3", "-p", "path:=/x/y"]
    assert ros_args(values=[1.0, 2.5]) == ["-p", "values:=[1.0, 2.5]"]


def test_new_bag_path(tmp_path, monkeypatch):
    assert B.new_bag_path(tmp_path / "bag") == tmp_path / "bag"
    (tmp_path / "old").mkdir()
    with pytest.raises(B.BagError, match=r"'.*old' already exists; refusing to overwrite a bag"):
        B.new_bag_path(tmp_path / "old")
    (tmp_path / "file").write_text("")
    with pytest.raises(B.BagError, match="is not a directory"):
        B.new_bag_path(tmp_path / "file" / "bag")
    monkeypatch.chdir(tmp_path)
    assert B.new_bag_path("  ").name.startswith("rosbag2_")
