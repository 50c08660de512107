"""Freed large blocks go back to the operating system (glibc's malloc): :func:`return_large_blocks`.

glibc serves a block of at least ``M_MMAP_THRESHOLD`` bytes (128 KiB to start) by its own ``mmap`` and
returns it to the system when freed, but after the first such block is freed it raises the threshold to
that block's size (up to 32 MiB), so later blocks of that size are carved out of the heap instead. A
process that builds a large set of arrays again and again (the tracker: one gain design of tens of MB per
reference, the new one built while the old one is still installed, on a new thread each time) then keeps
the freed designs' pages resident between the small objects that pin the heap: its VmRSS grew by about
one design per run (docs/reliability.md, Soak). A fixed threshold turns the adjustment off, so a design's
arrays are mapped and unmapped whole, and the process holds the designs alive, nothing more.
"""
from __future__ import annotations

import ctypes
import ctypes.util

M_MMAP_THRESHOLD = -3            # glibc's mallopt parameter number (malloc.h)
LARGE_BLOCK = 256 * 1024         # [bytes] blocks from this size up are mapped on their own


def return_large_blocks(threshold: int = LARGE_BLOCK) -> bool:
    """Fix glibc's mmap threshold at ``threshold`` bytes for this process (module docstring). True when
    set; False where the C library has no ``mallopt`` (not glibc), which changes nothing."""
    if not 0 < threshold <= 32 * 2**20:
        raise ValueError(f"threshold: must be in (0, 32 MiB] bytes, got {threshold}")
    try:
        mallopt = ctypes.CDLL(ctypes.util.find_library("c") or None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, int(threshold)))
