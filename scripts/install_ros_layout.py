#!/usr/bin/env python3
"""Install the ROS layout of spacecraft_gnc (setup.py's data_files) into a prefix, for editable installs.

``pip install -e .`` installs the console scripts but not data_files, so an editable venv would lack what
``ros2 run`` and the ament index need: ``lib/spacecraft_gnc/<exe>``, ``share/spacecraft_gnc/package.xml``,
``share/ament_index/resource_index/packages/spacecraft_gnc`` and ``share/spacecraft_gnc/config``. This copies
exactly the list setup.py declares (``ros_data_files()``), so there is one list.

usage: python scripts/install_ros_layout.py [PREFIX]   (default: sys.prefix)
"""
from __future__ import annotations

import os
import runpy
import shutil
import sys
from pathlib import Path

TOP = Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    prefix = Path(argv[1]).resolve() if len(argv) > 1 else Path(sys.prefix)
    os.chdir(TOP)
    setup_globals = runpy.run_path(str(TOP / "setup.py"), run_name="spacecraft_gnc_layout")
    n = 0
    for dest, files in setup_globals["ros_data_files"]():
        target = prefix / dest
        target.mkdir(parents=True, exist_ok=True)
        for f in files:
            shutil.copy2(TOP / f, target / Path(f).name)
            n += 1
    print(f"install_ros_layout: {n} file(s) into {prefix}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
