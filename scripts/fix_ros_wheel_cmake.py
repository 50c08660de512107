#!/usr/bin/env python3
"""Rewrite the wheel-build-machine paths in the ROS 2 wheels' exported CMake files.

About 20 files ``share/*/cmake/export_*__rosidl_generator_pyExport.cmake`` of the PyPI ROS 2 wheels name
``/opt/python/cp311-cp311/include/python3.11`` and that machine's numpy include directory as
INTERFACE_INCLUDE_DIRECTORIES; CMake refuses imported targets with non-existent include paths. This
rewrites them to this interpreter's real include directories. Idempotent: prints how many files changed.

usage: python fix_ros_wheel_cmake.py [PREFIX]   (default: sys.prefix, i.e. the venv)
"""
from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

BUILD_ROOT = re.compile(r"/opt/python/cp3\d+-cp3\d+")


def real_paths() -> dict[str, str]:
    import numpy
    return {
        "python_include": sysconfig.get_paths()["include"],
        "numpy_include": numpy.get_include(),
    }


def fix_text(text: str, paths: dict[str, str]) -> str:
    def repl(match: re.Match) -> str:
        path = match.group(0)
        if "numpy" in path:
            return paths["numpy_include"]
        return paths["python_include"]
    return re.sub(BUILD_ROOT.pattern + r"[^;\"\s)]*", repl, text)


def main(argv: list[str]) -> int:
    prefix = Path(argv[1]) if len(argv) > 1 else Path(sys.prefix)
    paths = real_paths()
    for p in paths.values():
        if not Path(p).is_dir():
            print(f"fix_ros_wheel_cmake: expected include directory missing: {p}", file=sys.stderr)
            return 1
    changed = 0
    for f in sorted(prefix.glob("share/*/cmake/*.cmake")):
        text = f.read_text()
        if not BUILD_ROOT.search(text):
            continue
        f.write_text(fix_text(text, paths))
        changed += 1
    print(f"fix_ros_wheel_cmake: rewrote {changed} file(s) under {prefix}/share")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
