"""A least-recently-used cache of a fixed capacity (0: keeps nothing): the transfer service's solutions."""
from __future__ import annotations

import collections


class LRUCache:
    def __init__(self, capacity: int):
        self.capacity = int(capacity)
        self._data: collections.OrderedDict = collections.OrderedDict()

    def get(self, key):
        if key not in self._data:
            return None
        self._data.move_to_end(key)
        return self._data[key]

    def put(self, key, value) -> None:
        if self.capacity <= 0:
            return
        self._data[key] = value
        self._data.move_to_end(key)
        while len(self._data) > self.capacity:
            self._data.popitem(last=False)

    def __len__(self) -> int:
        return len(self._data)
