"""``gnc view``: watch a run in Foxglove, live or recorded (docs/foxglove.md).

    gnc view [--host 127.0.0.1] [--port 8765] [--namespace /gnc]     live: the foxglove_node bridge
    gnc view RUN                                                     recorded: which file to open

Live, the bridge (``foxglove_node`` with config/foxglove_node.yaml) runs in this process until Ctrl-C:
open the printed ``ws://`` URL in Foxglove (Open connection > Foxglove WebSocket) and import
config/foxglove_layout.json. With RUN (a run folder such as ``runs/demo-...``, its bag directory or the
``.mcap`` file) nothing is started: the MCAP file and the layout to open are printed.
"""
from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser("view", help="watch a run in Foxglove: the live bridge, or which bag to open",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", metavar="RUN", nargs="?", help="a recorded run (run folder, bag directory or .mcap); "
                   "without it, start the live bridge")
    p.add_argument("--host", default="127.0.0.1", help="address the bridge binds (default: loopback only)")
    p.add_argument("--port", type=int, default=8765, help="the bridge's port (0: any free port)")
    p.add_argument("--namespace", default=None, help="the satellite's namespace (default /gnc)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    import sys
    from ..ros.environment import config_path
    try:
        layout = config_path("foxglove_layout.json")
    except FileNotFoundError:          # installed without the source tree: setup.py ships config/*.yaml only
        layout = "config/foxglove_layout.json of the spacecraft_gnc source tree"
    if args.run is not None:
        from ..bag import BagError, find_bag
        try:
            bag = find_bag(args.run)
        except BagError as exc:
            print(f"gnc view: {exc}", file=sys.stderr)
            return 2
        for mcap in sorted(bag.glob("*.mcap")):
            print(f"open in Foxglove (Open local file): {mcap}")
        print(f"layout (Layouts > Import from file): {layout}")
        return 0
    from ..nodes import foxglove_node
    ros_args = ["--params-file", str(config_path("foxglove_node.yaml")),
                "-p", f"host:={args.host}", "-p", f"port:={args.port}"]
    if args.namespace:
        ros_args += ["-r", f"__ns:={args.namespace}"]
    print(f"layout (Layouts > Import from file): {layout}\nstarting the bridge; Ctrl-C stops it", flush=True)
    return foxglove_node.main(["gnc-view", "--ros-args", *ros_args])
