"""Latest-frame-wins hand-over from the socket thread to the tracker thread: one slot, drops counted."""

from __future__ import annotations

import threading
from typing import Generic, TypeVar

Item = TypeVar("Item")


class LatestMailbox(Generic[Item]):
    """Holds at most one waiting item; a new one replaces it (and counts a drop). Memory stays bounded."""

    def __init__(self) -> None:
        self._item: Item | None = None
        self._ready = threading.Condition()
        self.dropped = 0

    def put(self, item: Item) -> None:
        """Leave `item` for the consumer, replacing (dropping) any item still waiting."""
        with self._ready:
            if self._item is not None:
                self.dropped += 1
            self._item = item
            self._ready.notify()

    def take(self, timeout: float) -> Item | None:
        """The waiting item, waiting up to `timeout` s for one; None if none came."""
        with self._ready:
            if self._item is None:
                self._ready.wait(timeout)
            item, self._item = self._item, None
            return item
