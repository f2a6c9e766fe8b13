"""``Kept``: the last values by key, the least recently used let go first, safe across threads."""

from __future__ import annotations

import threading

import pytest

from solver.kept import Kept


def test_the_least_recently_used_goes_first():
    kept: Kept[str, int] = Kept(2)
    assert kept.put("a", 1) == 1 and kept.put("b", 2) == 2
    assert kept.get("a") == 1  # a is now the most recently used
    kept.put("c", 3)
    assert kept.get("b") is None and kept.get("a") == 1 and kept.get("c") == 3 and len(kept) == 2
    kept.put("a", 4)  # put again: replaced, and the most recently used
    kept.put("d", 5)
    assert kept.get("c") is None and kept.get("a") == 4
    kept.clear()
    assert len(kept) == 0 and kept.get("a") is None


def test_a_size_below_one_is_refused():
    with pytest.raises(ValueError, match="at least 1"):
        Kept(0)


def test_threads_never_leave_more_than_its_size():
    kept: Kept[int, int] = Kept(8)
    start = threading.Barrier(4)

    def work(t: int) -> None:
        start.wait()
        for i in range(2000):
            kept.put(t * 10_000 + i, i)
            kept.get(t * 10_000 + i - 3)

    threads = [threading.Thread(target=work, args=(t,)) for t in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert len(kept) == 8
