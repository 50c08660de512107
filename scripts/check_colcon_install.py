#!/usr/bin/env python3
"""Check a colcon install of the three packages the way `ros2 run spacecraft_gnc <exe>` resolves it.

usage: python scripts/check_colcon_install.py INSTALL_BASE
With AMENT_PREFIX_PATH = the colcon install prefixes (as `source install/setup.bash` sets), the ament
index must find spacecraft_gnc, spacecraft_gnc_msgs and tf2_msgs in INSTALL_BASE, and
lib/spacecraft_gnc/<exe> must exist and be executable for every entry of setup.py's EXECUTABLES.
"""
from __future__ import annotations

import os
import runpy
import sys
from pathlib import Path

TOP = Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    base = Path(argv[1]).resolve()
    packages = ("spacecraft_gnc", "spacecraft_gnc_msgs", "tf2_msgs")
    prefixes = [base / pkg for pkg in packages]
    os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join(str(p) for p in prefixes)
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    problems = []
    for pkg, prefix in zip(packages, prefixes):
        found = Path(get_package_prefix(pkg))
        if found != prefix:
            problems.append(f"{pkg}: ament index gives {found}, expected {prefix}")
        if not (Path(get_package_share_directory(pkg)) / "package.xml").is_file():
            problems.append(f"{pkg}: no package.xml in its share directory")
    exes = runpy.run_path(str(TOP / "setup.py"), run_name="colcon_check")["EXECUTABLES"]
    lib = Path(get_package_prefix("spacecraft_gnc")) / "lib" / "spacecraft_gnc"
    for exe in exes:
        path = lib / exe
        if not (path.is_file() and os.access(path, os.X_OK)):
            problems.append(f"ros2 run spacecraft_gnc {exe}: {path} missing or not executable")
    for pkg in packages[1:]:
        if not list((base / pkg).glob(f"lib/python3*/site-packages/{pkg}/msg")):
            problems.append(f"{pkg}: no generated Python package in the install")
    for p in problems:
        print(f"check_colcon_install: {p}", file=sys.stderr)
    if not problems:
        print(f"check_colcon_install: {len(packages)} packages indexed in {base}; {len(exes)} executables "
              f"under {lib}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
