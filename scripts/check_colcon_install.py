#!/usr/bin/env python3
"""Check a colcon install of both packages the way `ros2 run spacecraft_gnc <exe>` resolves it.

usage: python scripts/check_colcon_install.py INSTALL_BASE
With AMENT_PREFIX_PATH = the colcon install prefixes (as `source install/setup.bash` sets), the ament
index must find both packages in INSTALL_BASE, and lib/spacecraft_gnc/<exe> must exist and be executable
for every entry of setup.py's EXECUTABLES.
"""
from __future__ import annotations

import os
import runpy
import sys
from pathlib import Path

TOP = Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    base = Path(argv[1]).resolve()
    prefixes = [base / "spacecraft_gnc", base / "spacecraft_gnc_msgs"]
    os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join(str(p) for p in prefixes)
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    problems = []
    for pkg, prefix in zip(("spacecraft_gnc", "spacecraft_gnc_msgs"), prefixes):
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
    msgs_py = list((base / "spacecraft_gnc_msgs").glob("lib/python3*/site-packages/spacecraft_gnc_msgs/msg"))
    if not msgs_py:
        problems.append("spacecraft_gnc_msgs: no generated Python package in the install")
    for p in problems:
        print(f"check_colcon_install: {p}", file=sys.stderr)
    if not problems:
        print(f"check_colcon_install: both packages indexed in {base}; {len(exes)} executables under {lib}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
