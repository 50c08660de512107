"""spacecraft_gnc.service.heap: the tracker process keeps the gain designs alive and no more. A fresh
process set up as tracker_node's main sets itself up designs references one after another, each on its own
thread and built while the previous one is installed (as the node's LatestJob does); its resident memory
after the later designs stays within half a design of what it was after the first. Without the fixed mmap
threshold glibc kept about one freed design per reference resident (docs/reliability.md, Soak)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from spacecraft_gnc.service.heap import return_large_blocks

ROOT = Path(__file__).resolve().parents[3]

DESIGNS = """
import gc, json, threading
import numpy as np
from adcs_planner.spacecraft import load_spacecraft
from adcs_tracker.controllers import design_controller
from adcs_tracker.synthetic import synthetic_reference
from spacecraft_gnc.nodes import tracker_node
from spacecraft_gnc.service.latest_job import LatestJob

tracker_node.run_node = lambda *args, **kwargs: 0
tracker_node.main([])                          # the node process's own set-up, without spinning a node

def rss_kib():
    return next(int(line.split()[1]) for line in open("/proc/self/status") if line.startswith("VmRSS"))

reference, sc = synthetic_reference("smooth", T=200.0, h=1.0, seed=6, level=0.5), load_spacecraft(None)
installed = threading.Event()
designs = LatestJob(lambda job: design_controller(reference, sc, dt=0.1), serial=False,
                    on_installed=lambda job: installed.set())
rss, size = [], 0
for i in range(4):
    installed.clear()
    designs.submit(i)
    assert installed.wait(600.0)
    gc.collect()
    rss.append(rss_kib())
    gains = designs.installed.result
    size = sum(v.nbytes for v in vars(gains).values() if isinstance(v, np.ndarray))
    del gains
print(json.dumps({"rss_kib": rss, "design_bytes": size}))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="VmRSS from /proc, glibc's malloc")
def test_tracker_process_keeps_one_design_resident():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", DESIGNS], env=env, capture_output=True, text=True, timeout=1200)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout.strip().splitlines()[-1])
    growth = (max(r["rss_kib"][1:]) - r["rss_kib"][0]) * 1024
    assert r["design_bytes"] > 4e6                 # a design big enough for its pages to show
    assert growth < 0.5 * r["design_bytes"], (r, growth)


def test_threshold_is_checked():
    with pytest.raises(ValueError, match="threshold"):
        return_large_blocks(0)
    assert return_large_blocks() in (True, False)
