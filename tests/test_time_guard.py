"""The time guard's rules (hippo_ros.time_guard.StampGuard, docs/reliability.md §1), on their own."""
import pytest

from hippo_ros.time_guard import FUTURE, OK, RESTART, STALE, StampGuard

P = 10_000_000          # 100 Hz


def _no_clock():
    return None


def test_a_regular_stream_never_reads_the_clock():
    g = StampGuard(P, future_ticks=3, restart_ticks=5)
    reads = []

    def clock():
        reads.append(1)
        return 0

    assert g.check(0, None, clock) == OK                 # the first tick: the clock is the only reference
    for k in range(1, 100):
        assert g.check(k * P, (k - 1) * P, clock) == OK
    assert len(reads) == 1


@pytest.mark.parametrize("clock_ns,last_ns,stamp,verdict", [
    (20 * 10**9, 20 * 10**9 - P, 1000 * 10**9, FUTURE),       # the tester's 1000 s against a clock near 20 s
    (20 * 10**9, None, 20 * 10**9 + 3 * P, OK),                # exactly at the tolerance
    (20 * 10**9, None, 20 * 10**9 + 3 * P + 1, FUTURE),        # 1 ns beyond it
    (0, 5 * 10**9, 5 * 10**9 + 4 * P, FUTURE),                 # the clock lags: the last tick is the reference
    (None, 5 * 10**9, 5 * 10**9 + 4 * P, FUTURE),              # no clock yet
    (None, None, 1000 * 10**9, OK),                            # nothing to compare with: accepted
    (30 * 10**9, 5 * 10**9, 29 * 10**9, OK),                   # a gap forward within the clock
])
def test_future_stamps(clock_ns, last_ns, stamp, verdict):
    g = StampGuard(P, future_ticks=3, restart_ticks=5)
    assert g.check(stamp, last_ns, lambda: clock_ns) == verdict


def test_extra_tolerance_for_setpoints_published_ahead():
    g = StampGuard(P, future_ticks=3, restart_ticks=5)
    assert g.is_future(10**9 + 50 * P, 10**9, _no_clock)
    assert not g.is_future(10**9 + 50 * P, 10**9, _no_clock, extra_ns=100 * P)


def test_a_run_of_older_stamps_is_a_new_time_base():
    g = StampGuard(P, future_ticks=3, restart_ticks=5)
    last = 20 * 10**9
    verdicts = [g.check(k * P, last, _no_clock) for k in range(5)]
    assert verdicts == [STALE] * 4 + [RESTART]
    # after the restart the count starts again
    assert g.check(0, last, _no_clock) == STALE


def test_scattered_old_stamps_are_not_a_new_time_base():
    """Late or reordered messages (not rising among themselves) never add up to a restart."""
    g = StampGuard(P, future_ticks=3, restart_ticks=3)
    last = 10 * 10**9
    for _ in range(10):
        assert g.check(last - 5 * P, last, _no_clock) == STALE        # the same old stamp again and again
    assert g.check(last - 7 * P, last, _no_clock) == STALE
    assert g.check(last - 6 * P, last, _no_clock) == STALE
    assert g.check(last + P, last, _no_clock) == OK                   # a good tick ends the run of old ones
    assert g.check(last - 5 * P, last + P, _no_clock) == STALE
    assert g.check(last - 4 * P, last + P, _no_clock) == STALE


@pytest.mark.parametrize("args", [(0, 3, 5), (P, -1, 5), (P, 3, 0)])
def test_bad_configuration(args):
    with pytest.raises(ValueError):
        StampGuard(*args)
