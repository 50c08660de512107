"""Load: 200 SolveTransfer requests (valid, invalid, duplicates) at once against one node process: every
request is answered, the node stays up, and its memory (VmRSS from /proc) stays bounded. About 10 s on
the real core (20 distinct Bryson-Ho-like solves), so it is not marked slow."""
from __future__ import annotations

import math
import random
import time

import pytest

from test_transfer_node import start_node
from support.transfer_client import ServiceClient, descendants, make_request

pytestmark = pytest.mark.ros


def rss_kib(pid: int) -> int:
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def mixed_requests(n: int, seed: int = 8) -> tuple[list, int]:
    """n requests: ~30% invalid (each kind), the rest valid 2D transfers with many duplicates."""
    rng = random.Random(seed)
    valid = [dict(final_radius=round(rng.uniform(1.1, 2.0), 3), thrust=round(rng.uniform(0.1, 0.2), 3),
                  mass_flow_rate=-0.07488, trajectory_samples=rng.choice([0, 50]))
             for _ in range(20)]
    invalid = [dict(final_radius=1.0, thrust=0.1), dict(final_radius=-1.0, thrust=0.1),
               dict(final_radius=2.0, thrust=0.0), dict(final_radius=2.0, thrust=math.nan),
               dict(final_radius=2.0, thrust=0.1, inclination=7.0), dict(final_radius=2.0, thrust=0.1,
                                                                          formulation="nope"),
               dict(final_radius=2.0, thrust=0.1, mass_flow_rate=1.0),
               dict(final_radius=2.0, thrust=0.1, trajectory_samples=10**7)]
    fields = [rng.choice(invalid) if rng.random() < 0.3 else rng.choice(valid) for _ in range(n)]
    n_invalid = sum(1 for f in fields if f in invalid)
    return [make_request(**f) for f in fields], n_invalid


def test_200_requests_all_answered_memory_bounded(node_processes, ros_context):
    proc = start_node(node_processes, "cache_size:=64")
    client = ServiceClient(ros_context)
    try:
        client.wait_ready()
        warm = client.call(make_request(final_radius=1.525, thrust=0.1405, mass_flow_rate=-0.07488))
        assert warm.success, warm.message
        rss_before = rss_kib(proc.pid)
        requests, n_invalid = mixed_requests(200)
        t0 = time.monotonic()
        responses, _ = client.call_many(requests, timeout=170)
        wall = time.monotonic() - t0
        rss_after = rss_kib(proc.pid)
        answered = sum(1 for r in responses if r is not None)
        failed = [r.message for r in responses if not r.success]
        assert answered == 200
        assert len(failed) == n_invalid, failed[:5]
        assert proc.alive() and "Traceback" not in proc.log_text()
        # a second round of the same 200 comes from the cache and must not grow memory further
        again, _ = client.call_many(requests, timeout=60)
        assert [r.success for r in again] == [r.success for r in responses]
        rss_again = rss_kib(proc.pid)
        pool_rss = sum(rss_kib(pid) for pid in descendants(proc.pid))
    finally:
        client.close()
    proc.stop()
    log = proc.log_text()
    summary = log[log.index("shutting down:"):].splitlines()[0]
    print(f"\nload: 200 sent, {answered} answered, {n_invalid} invalid, wall {wall:.1f} s, "
          f"node RSS {rss_before} -> {rss_after} -> {rss_again} KiB (fork server + workers {pool_rss} KiB); "
          f"node: {summary}")
    assert rss_after - rss_before < 60 * 1024
    assert rss_again - rss_after < 10 * 1024
