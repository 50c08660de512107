"""spacecraft_gnc.service.sequence_gaps: the numbers a KEEP_LAST history overwrote, counted from the
writers' sequence numbers and source times, against a simulated reader history (writers with their own
periods, a reader that takes bursts at random and loses the oldest messages when it falls behind) whose
true drops are known."""
from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from spacecraft_gnc.service.sequence_gaps import SequenceGaps


def simulated_reader(rng, periods, duration: float, depth: int, jitter: float = 0.02):
    """(taken [(writer, seq, stamp_ns)], dropped per writer): writer w sends every ``periods[w]`` s (with
    ``jitter``) into a reader history of ``depth``; the reader takes a burst at random moments, the oldest
    messages overwritten while it is behind; at the end it takes everything, then each writer's last."""
    sends = []
    for w, period in enumerate(periods):
        t = rng.uniform(0.0, period)
        while t < duration:
            sends.append((t, w))
            t += period * (1.0 + jitter * rng.standard_normal())
    sends.sort()
    seqs, history, taken, dropped = [0] * len(periods), deque(), [], [0] * len(periods)
    for t, w in sends:
        seqs[w] += 1
        if len(history) == depth:
            dropped[history.popleft()[0]] += 1
        history.append((w, seqs[w], int(t * 1e9)))
        if rng.random() < 0.03:
            for _ in range(min(len(history), int(rng.integers(1, 3 * depth)))):
                taken.append(history.popleft())
    taken.extend(history)
    for w, period in enumerate(periods):
        seqs[w] += 1
        taken.append((w, seqs[w], int((duration + period) * 1e9)))
    for w in range(len(periods)):          # counted from each writer's first message taken (what came
        mine = [q for v, q, _ in taken if v == w]   # before it is indistinguishable from a late match)
        assert dropped[w] >= mine[0] - 1
        dropped[w] -= mine[0] - 1
    return taken, dropped


@pytest.mark.parametrize("periods", [(0.01,), (0.01, 0.01), (0.01, 0.013), (0.01, 0.01, 0.02)])
def test_the_count_equals_the_messages_the_history_overwrote(periods):
    rng = np.random.default_rng(len(periods))
    taken, dropped = simulated_reader(rng, periods, 60.0, depth=20)
    assert sum(dropped) > 1000                      # the history did overflow
    gaps = SequenceGaps()
    for _, seq, stamp in taken:
        gaps.take(seq, stamp, writers=len(periods))
    assert gaps.dropped == sum(dropped)
    assert gaps.taken == len(taken)


def test_one_writer_is_exact_without_source_times():
    rng = np.random.default_rng(7)
    taken, dropped = simulated_reader(rng, (0.01,), 30.0, depth=10)
    gaps = SequenceGaps()
    for _, seq, _ in taken:
        gaps.take(seq)
    assert gaps.dropped == sum(dropped) > 100


def test_nothing_is_counted_when_nothing_is_dropped():
    rng = np.random.default_rng(0)
    taken, dropped = simulated_reader(rng, (0.01, 0.01), 20.0, depth=10**6)
    assert sum(dropped) == 0
    gaps = SequenceGaps()
    for _, seq, stamp in taken:
        assert gaps.take(seq, stamp, writers=2) == 0
    assert gaps.dropped == 0


def test_a_writer_that_matched_late_is_not_counted_for_what_it_sent_before():
    gaps = SequenceGaps()
    for seq in range(1, 101):
        gaps.take(seq, writers=1)
    for a, b in zip(range(101, 201), range(501, 601)):   # a second writer, already at number 500
        gaps.take(a, writers=2)
        gaps.take(b, writers=2)
    assert gaps.dropped == 0
    gaps.take(205, writers=2)                         # then the first skips 201..204
    assert gaps.dropped == 4


def test_a_restarted_writer_opens_a_new_track():
    gaps = SequenceGaps()
    for seq in (1, 2, 3, 1, 2, 5):                    # the writer restarted at 1, then skipped 3, 4
        gaps.take(seq, writers=1)
    assert gaps.dropped == 2


def test_unnumbered_messages_count_nothing():
    gaps = SequenceGaps()
    assert gaps.take(None) == 0 and gaps.take(0) == 0
    assert gaps.dropped == 0 and gaps.taken == 2
