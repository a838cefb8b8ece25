"""Latest-frame-wins: one waiting item, the newest; every replaced item counted."""

import threading

from maris_vision.service.mailbox import LatestMailbox


def test_newest_wins_and_drops_are_counted():
    box = LatestMailbox()
    for i in range(5):
        box.put(i)
    assert box.take(0.0) == 4 and box.dropped == 4
    assert box.take(0.01) is None


def test_take_wakes_when_an_item_arrives():
    box = LatestMailbox()
    threading.Timer(0.05, box.put, args=("frame",)).start()
    assert box.take(5.0) == "frame" and box.dropped == 0
