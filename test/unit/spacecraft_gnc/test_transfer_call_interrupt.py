"""``gnc transfer-call --action``'s Ctrl-C (spacecraft_gnc.cli.transfer_clients): the first one only sets a
flag, which the wait loop raises as KeyboardInterrupt between two spins (never inside rclpy's executor or
action client, where it could leave them unable to send the cancel); the second one interrupts at once."""
from __future__ import annotations

import time

import pytest

from spacecraft_gnc.cli.transfer_clients import ServiceCall


class _Executor:
    def __init__(self):
        self.spins = 0

    def spin_once(self, timeout_sec=None):
        self.spins += 1


def _call():
    call = object.__new__(ServiceCall)     # the wait loop and the handler only: no ROS context
    call.interrupted, call.executor = False, _Executor()
    return call


def test_the_first_ctrl_c_is_raised_by_the_wait_loop_between_spins():
    call = _call()
    ticks = iter(range(10**6))
    call._on_sigint(2, None)                              # noqa: SLF001  (what signal.signal calls)
    assert call.interrupted
    with pytest.raises(KeyboardInterrupt):
        call.spin_until(lambda: next(ticks) > 10**6, time.monotonic() + 60.0, "never")
    assert call.executor.spins == 0                       # raised before the next spin


def test_the_loop_spins_until_the_flag_and_the_second_ctrl_c_interrupts_at_once():
    call = _call()

    def predicate():
        if call.executor.spins == 3:
            call._on_sigint(2, None)                      # noqa: SLF001
        return False
    with pytest.raises(KeyboardInterrupt):
        call.spin_until(predicate, time.monotonic() + 60.0, "never")
    assert call.executor.spins == 3
    with pytest.raises(KeyboardInterrupt):
        call._on_sigint(2, None)                          # noqa: SLF001
