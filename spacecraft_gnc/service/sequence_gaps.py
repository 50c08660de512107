"""Messages a subscriber's history dropped, from the writers' sequence numbers (ROS-free).

A DDS writer numbers what it sends 1, 2, 3, ... (rmw's ``publication_sequence_number``, in the message
info of every message taken). A reliable subscription with a KEEP_LAST history of depth n that falls more
than n messages behind overwrites the oldest ones it has not taken; the rmw reports no message-lost event
for that (it acknowledged them), but the next message it takes from that writer skips their numbers.
:class:`SequenceGaps` counts the skipped numbers of one topic: ``dropped``.

rclpy's message info does not say which writer sent a message, so a topic with several writers (``/tf``:
plant and tracker) is followed as *tracks*, one per writer, each holding the last number it took, that
message's source time and the writer's period (from the messages it took one after the other). A message
continues the track whose last number is one less (no gap); else, while more writers are matched than
there are tracks, it opens a track of its own (a writer that matched late: what it sent before is not a
drop); else it continues, of the tracks whose last number is below its own, the one whose period predicts
its number best at its source time (the largest number below, for a track with no period yet), and counts
the numbers in between; else (lower than every track: a restarted writer) it opens a track. With one
writer the count is exact; with several, exact as long as each writer keeps its period (the suite's loop
topics: one message per control step) or its drops are told apart by the numbers alone (the unit tests).
Drops are counted from each writer's first message taken (what it sent before is indistinguishable from
what it sent before the match); drops after its last message taken are not seen (no later number shows
them).
"""
from __future__ import annotations



class SequenceGaps:
    """One topic's tracks (module docstring); :meth:`take` per message, ``dropped`` the count so far."""

    def __init__(self):
        self.tracks: list[list] = []     # [last number, its source time [ns] or None, period [ns] or None,
        self.dropped = 0                 #  when (taken count)] per track
        self.taken = 0

    def take(self, seq: int | None, stamp_ns: int | None = None, writers=None) -> int:
        """Count message number ``seq`` (None or < 1: the rmw does not number messages; nothing counted)
        sent at ``stamp_ns`` (its source time; None: unknown); ``writers``: the writers matched now, or a
        callable giving it, asked only when no track continues (None: unknown). Returns the numbers it
        shows dropped (0 when none)."""
        self.taken += 1
        if seq is None or seq < 1:
            return 0
        seq = int(seq)
        below = [t for t in self.tracks if t[0] < seq]
        track = next((t for t in below if t[0] == seq - 1), None)
        gap = 0
        if track is not None:                               # continues a track: its period
            if stamp_ns is not None and track[1] is not None and stamp_ns > track[1]:
                dt = stamp_ns - track[1]
                track[2] = dt if track[2] is None else 0.8 * track[2] + 0.2 * dt
        elif not below or (writers is not None and _count(writers) > len(self.tracks)):
            track = [seq, None, None, self.taken]           # a writer matched late, or restarted
            self.tracks.append(track)
            if writers is not None and len(self.tracks) > _count(writers):   # a writer gone: its track
                self.tracks.remove(min(self.tracks, key=lambda t: t[3]))     # is the one idle longest
        else:
            track = min(below, key=lambda t: _miss(t, seq, stamp_ns))
            gap = seq - track[0] - 1
        track[0], track[1], track[3] = seq, stamp_ns, self.taken
        self.dropped += gap
        return gap


def _count(writers) -> int:
    return max(int(writers() if callable(writers) else writers), 1)


def _miss(track, seq: int, stamp_ns: int | None) -> float:
    """How far ``seq`` is from what ``track``'s writer would have numbered at ``stamp_ns``."""
    last, last_ns, period = track[0], track[1], track[2]
    if stamp_ns is None or last_ns is None or not period:
        return float(seq - last)                            # the largest number below first
    return abs(seq - (last + (stamp_ns - last_ns) / period))
