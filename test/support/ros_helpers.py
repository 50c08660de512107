"""Helpers for in-process rclpy tests: spin until a condition holds, with a timeout."""
from __future__ import annotations

import time


def spin_until(executor, predicate, timeout: float = 10.0, what: str = "condition"):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout} s waiting for {what}")
        executor.spin_once(timeout_sec=0.05)
