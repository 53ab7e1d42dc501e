"""The hand-off never makes the run's thread wait on a slow sink (unless told to), drops
only hand samples, counts what it drops, and keeps the rare events in order."""

from __future__ import annotations

import threading
from collections.abc import Sequence

from reachflow_rerun.handoff import BATCH_EVENTS, BATCH_S, HAND, Handoff, Item


class GatedSink:
    """Takes batches only while its gate is open; records what it took, in order."""

    def __init__(self, open_: bool = True) -> None:
        self.gate = threading.Event()
        if open_:
            self.gate.set()
        self.items: list[Item] = []

    def __call__(self, batch: Sequence[Item]) -> None:
        self.gate.wait()
        self.items.extend(batch)


def hands(start: int, n: int) -> list[Item]:
    return [(HAND, (start + i) / 30, (0.0, 0.0, float(start + i))) for i in range(n)]


def feed(handoff: Handoff, items: list[Item], timeout_s: float = 10.0) -> bool:
    """Put every item from another thread; False if that thread was still stuck."""
    worker = threading.Thread(target=lambda: [handoff.put(item) for item in items])
    worker.start()
    worker.join(timeout_s)
    return not worker.is_alive()


def test_a_stuck_sink_costs_hand_samples_not_time_nor_rare_events() -> None:
    sink = GatedSink(open_=False)
    handoff = Handoff(sink, capacity=2, wait=False)
    items = hands(0, 3000)
    items[1500:1500] = [("area", 50.0, "Q1"), ("prediction", 50.0, "Q1", {"Q1": 1.0})]
    assert feed(handoff, items)  # the run's thread never waited
    assert handoff.dropped[HAND] > 0
    sink.gate.set()
    assert handoff.close(timeout_s=10.0)
    kinds = [item[0] for item in sink.items]
    assert kinds.count("area") == 1 and kinds.count("prediction") == 1
    delivered = kinds.count(HAND)
    assert delivered + handoff.dropped[HAND] == 3000
    assert set(handoff.dropped) == {HAND}
    times = [item[1] for item in sink.items]
    assert times == sorted(times)  # what is kept stays in the run's order


def test_a_waiting_handoff_delivers_everything_in_order() -> None:
    sink = GatedSink()
    handoff = Handoff(sink, capacity=1, wait=True)
    items = hands(0, 5000)
    assert feed(handoff, items)
    assert handoff.close(timeout_s=10.0)
    assert sink.items == items and handoff.dropped_total == 0


def test_batches_are_cut_by_count_and_by_run_time() -> None:
    batches: list[int] = []
    handoff = Handoff(lambda batch: batches.append(len(batch)), capacity=100, wait=True)
    for item in hands(0, BATCH_EVENTS * 2):  # 30 Hz: 0.1 s is every 4th sample
        handoff.put(item)
    assert handoff.close(timeout_s=10.0)
    assert max(batches) <= int(BATCH_S * 30) + 2 and sum(batches) == BATCH_EVENTS * 2
    batches.clear()
    dense = Handoff(lambda batch: batches.append(len(batch)), capacity=100, wait=True)
    for i in range(BATCH_EVENTS + 10):  # all within a millisecond: cut by count
        dense.put((HAND, i * 1e-6, None))
    assert dense.close(timeout_s=10.0)
    assert batches == [BATCH_EVENTS, 10]


def test_a_failing_sink_is_reported_and_never_blocks_the_run() -> None:
    calls = []

    def broken(batch: Sequence[Item]) -> None:
        calls.append(len(batch))
        raise RuntimeError("viewer went away")

    handoff = Handoff(broken, capacity=1, wait=True)
    assert feed(handoff, hands(0, 3000))
    assert handoff.close(timeout_s=10.0)
    assert isinstance(handoff.error, RuntimeError) and len(calls) == 1
