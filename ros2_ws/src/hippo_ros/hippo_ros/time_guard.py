"""Which stamps a node acts on: none from the future, and a new time base when time runs back.

A node that remembers its last tick (the controller's derivative memory and answer memory, an
estimator's buffer) is stalled for good by one message stamped in the future: every real tick after
it is "older than the last one" (issue 20). The rules, derived in docs/reliability.md §1:

* a stamp more than ``future_ticks`` periods ahead of the node's clock, or of the last stamp it
  acted on when that is later, is *future*: rejected (zero torque, a warning, a count) and never
  the last tick. The clock is asked only for a stamp more than a period ahead of the last one, so a
  tick of a regular stream costs no clock read; without a clock (sim time before its first /clock)
  the last stamp is the only reference;
* a stamp older than the last one is *stale*; ``restart_ticks`` stale stamps in a row, each later
  than the one before, are a source on a new time base (a restarted simulator, a bag replayed from
  its start): *restart*, the node starts over on them;
* the node's clock jumping back (``watch_clock``: rclpy's jump callback with a ``JumpThreshold``,
  as ROS nodes watch for a replayed or reset ``/clock``) restarts it too.

``StampGuard`` is plain Python (no rclpy), so the rules are unit-tested on their own; ``clock_ns`` and
``watch_clock`` are the node side.
"""
from __future__ import annotations

from typing import Callable, Optional

OK = "ok"
FUTURE = "future"
STALE = "stale"
RESTART = "restart"


class StampGuard:
    """The verdict on each stamp (``check``), for a node on ticks of ``period_ns``."""

    def __init__(self, period_ns: int, future_ticks: int, restart_ticks: int):
        self.configure(period_ns, future_ticks, restart_ticks)
        self._stale_run = 0
        self._stale_last = None

    def configure(self, period_ns: int, future_ticks: int, restart_ticks: int) -> None:
        if period_ns <= 0 or future_ticks < 0 or restart_ticks < 1:
            raise ValueError(f"StampGuard needs period_ns > 0, future_ticks >= 0, restart_ticks >= 1; got "
                             f"{period_ns}, {future_ticks}, {restart_ticks}")
        self.period_ns, self.future_ticks, self.restart_ticks = int(period_ns), int(future_ticks), int(restart_ticks)

    @property
    def tolerance_ns(self) -> int:
        return self.future_ticks * self.period_ns

    def reset(self) -> None:
        self._stale_run, self._stale_last = 0, None

    def check(self, stamp_ns: int, last_ns: Optional[int], clock: Callable[[], Optional[int]],
              extra_ns: int = 0) -> str:
        """OK, FUTURE, STALE or RESTART for ``stamp_ns``, given the last stamp acted on (None: none yet)
        and the node's clock (a callable giving ns, or None when it has no time yet; called only when
        needed). ``extra_ns`` widens the future tolerance (setpoints published ahead)."""
        if last_ns is not None and stamp_ns < last_ns:
            if self._stale_last is not None and stamp_ns > self._stale_last:
                self._stale_run += 1
            else:
                self._stale_run = 1
            self._stale_last = stamp_ns
            if self._stale_run >= self.restart_ticks:
                self.reset()
                return RESTART
            return STALE
        if self.is_future(stamp_ns, last_ns, clock, extra_ns):
            return FUTURE
        self.reset()
        return OK

    def is_future(self, stamp_ns: int, last_ns: Optional[int], clock: Callable[[], Optional[int]],
                  extra_ns: int = 0) -> bool:
        """The future rule alone (no stale bookkeeping)."""
        if last_ns is not None and stamp_ns <= last_ns + self.period_ns:
            return False
        now = clock()
        refs = [r for r in (now, last_ns) if r is not None]
        return bool(refs) and stamp_ns > max(refs) + self.tolerance_ns + extra_ns


def clock_ns(clock) -> Optional[int]:
    """An rclpy clock's time in ns, or None for sim time that has no /clock yet (time 0)."""
    t = clock.now().nanoseconds
    if t == 0 and clock.ros_time_is_active:
        return None
    return t


def watch_clock(clock, back_ns: int, on_jump: Callable[[str], None]):
    """Call ``on_jump(what)`` when ``clock`` jumps back by more than ``back_ns`` or ROS time is switched
    on or off (rclpy's jump callback). Keep the returned handle as long as the watch should last."""
    from rclpy.clock import ClockChange, JumpThreshold
    from rclpy.duration import Duration

    def post(jump):
        if jump.clock_change in (ClockChange.ROS_TIME_ACTIVATED, ClockChange.ROS_TIME_DEACTIVATED):
            on_jump(f"ROS time {'activated' if jump.clock_change == ClockChange.ROS_TIME_ACTIVATED else 'deactivated'}")
        else:
            on_jump(f"the clock jumped back by {-jump.delta.nanoseconds / 1e9:.6g} s")

    threshold = JumpThreshold(min_forward=None, min_backward=Duration(nanoseconds=-max(1, int(back_ns))),
                              on_clock_change=True)
    return clock.create_jump_callback(threshold, post_callback=post)


__all__ = ["StampGuard", "OK", "FUTURE", "STALE", "RESTART", "clock_ns", "watch_clock"]
