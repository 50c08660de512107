"""``gnc sros2-policy``: the suite's SROS2 access-control policy, generated from the name table.

    gnc sros2-policy [--namespace /gnc] [--output FILE]

One enclave per node (``<namespace>/<node>``), each granting exactly the node's topics and services of
spacecraft_gnc/ros/names.py (ENDPOINTS) plus what every rclpy node (and a lifecycle node) needs. Written
to stdout, or to FILE. The shipped config/sros2/policy.xml is this command's output for /gnc (a unit test
keeps it so). On a ROS 2 install with SROS2 (not these PyPI wheels, see docs/security.md):

    ros2 security create_permission KEYSTORE /gnc/plant_node config/sros2/policy.xml

No ROS import: runs without a ROS environment.
"""
from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser("sros2-policy", help="SROS2 policy XML (one enclave per node) from the name table",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--namespace", default=None, metavar="NS",
                   help="the satellite's namespace (default /gnc; as -r __ns:=NS moves the nodes)")
    p.add_argument("--output", "-o", default=None, metavar="FILE", help="write here instead of stdout")
    p.set_defaults(func=_run)


def _run(args) -> int:
    import sys
    from pathlib import Path
    from ..ros import names
    from ..ros.sros2_policy import policy_xml
    namespace = names.NAMESPACE if args.namespace is None else args.namespace
    try:
        text = policy_xml(namespace)
    except ValueError as exc:
        print(f"gnc sros2-policy: {exc}", file=sys.stderr)
        return 2
    if args.output is None:
        sys.stdout.write(text)
        return 0
    path = Path(args.output)
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        print(f"gnc sros2-policy: {path}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    print(f"{path}: {len(names.ENDPOINTS)} enclaves under {namespace}")
    return 0
