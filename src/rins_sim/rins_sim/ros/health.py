"""The level of a node's ``/diagnostics`` status from its inputs (pure: no rclpy).

:class:`InputHealth` turns, at each diagnostics publication, the node's message counters
into one of the standard ``diagnostic_msgs/DiagnosticStatus`` levels and a message a person
can read:

``OK``
    every started input flows at its expected rate and nothing was rejected in the window
    (before its first message an input is "waiting"; once the node has its last message it
    is "finished" and no longer checked);
``WARN``
    an input's rate over the last ``window_s`` is below ``min_rate_fraction`` of the
    expected rate (``"imu/data at 142 Hz, expected 200 Hz"``), or messages were rejected
    in the window (``"rejected 3 messages in the last 2 s (off_grid 3)"``);
``ERROR``
    a started, unfinished input had no message for ``stale_s`` (``"encoder stale: no
    message for 3.0 s"``), or the node reports a fault (the RINS stopped on an encoder
    drop-out).

Rates are messages per second of **ROS time** (the node's clock: ``/clock`` under
``use_sim_time``, so a run at 10 times real time still shows ``imu/data at 200 Hz``);
windows and staleness are **wall-clock** (steady) time, so a paused clock cannot hide a
stopped input. The counters are sampled at each call (no per-message work); the node calls
:meth:`InputHealth.update` from its diagnostics timer.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

OK = 0
WARN = 1
ERROR = 2
"""Levels, equal to ``diagnostic_msgs/DiagnosticStatus`` OK, WARN, ERROR."""
NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class _Snapshot:
    wall_ns: int
    ros_ns: int
    received: dict[str, int]
    rejected: dict[str, int]


class InputHealth:
    """Diagnostics level of a node's inputs (module docstring).

    Parameters
    ----------
    expected_hz : mapping of str to float
        Input name (as shown, e.g. ``imu/data``) -> expected rate [Hz of ROS time].
    window_s : float
        Window of the rate and rejection checks [s, wall clock], > 0.
    min_rate_fraction : float
        WARN below this fraction of the expected rate (0 disables the rate check).
    stale_s : float
        ERROR when a started, unfinished input had no message for this long [s, wall].
    """

    def __init__(self, expected_hz: Mapping[str, float], window_s: float,
                 min_rate_fraction: float, stale_s: float) -> None:
        if not window_s > 0.0 or not stale_s > 0.0:
            raise ValueError("window_s and stale_s must be > 0")
        self.expected_hz = dict(expected_hz)
        self.window_ns = int(window_s * NS_PER_S)
        self.window_s = window_s
        self.min_rate_fraction = min_rate_fraction
        self.stale_ns = int(stale_s * NS_PER_S)
        self._snaps: deque[_Snapshot] = deque()
        self._last_change_ns: dict[str, int] = {}
        self.rates_hz: dict[str, float] = {}
        """Latest measured rate of each input over the window (absent: not measured)."""

    def update(self, wall_ns: int, ros_ns: int, received: Mapping[str, int],
               rejected: Mapping[str, int] | None = None,
               finished: Mapping[str, bool] | None = None, fault: str = "",
               state: str = "running", warning: str = "") -> tuple[int, str]:
        """Sample the counters now; return ``(level, message)``.

        Parameters
        ----------
        wall_ns : int
            Steady clock now [ns].
        ros_ns : int
            The node's ROS time now [ns].
        received : mapping of str to int
            Messages received so far per input (keys of ``expected_hz``; missing = 0).
        rejected : mapping of str to int, optional
            Rejected messages so far per kind.
        finished : mapping of str to bool, optional
            Inputs that delivered everything the node needs (not checked any more).
        fault : str
            Non-empty: a fault of the node (ERROR with this message).
        state : str
            The node's state, the message when all is well.
        warning : str
            Non-empty: a standing warning of the node (WARN with this message, e.g. the
            start-up plausibility check of its IMU samples).
        """
        recv = {name: int(received.get(name, 0)) for name in self.expected_hz}
        rej = {k: int(v) for k, v in (rejected or {}).items()}
        done = {name for name, f in (finished or {}).items() if f}
        prev = self._snaps[-1] if self._snaps else None
        for name, n in recv.items():
            if n > 0 and (prev is None or n != prev.received.get(name, 0)):
                self._last_change_ns[name] = wall_ns
        now = _Snapshot(wall_ns, ros_ns, recv, rej)
        self._snaps.append(now)
        # keep the newest snapshot at least a window old as the reference
        while len(self._snaps) >= 2 and self._snaps[1].wall_ns <= wall_ns - self.window_ns:
            self._snaps.popleft()
        ref = self._snaps[0] if self._snaps[0].wall_ns <= wall_ns - self.window_ns else None

        issues: list[tuple[int, str]] = []
        if fault:
            issues.append((ERROR, fault))
        if warning:
            issues.append((WARN, warning))
        rates = []
        self.rates_hz = {}
        for name, hz in self.expected_hz.items():
            if name in done:
                continue
            if recv[name] == 0:
                continue  # not started: waiting
            quiet_ns = wall_ns - self._last_change_ns.get(name, wall_ns)
            if quiet_ns >= self.stale_ns:
                issues.append((ERROR, f"{name} stale: no message for {quiet_ns / NS_PER_S:.1f} s"))
                continue
            if ref is None or ref.received.get(name, 0) == 0 or ros_ns <= ref.ros_ns:
                continue  # no full window of flowing data (or the clock stood still)
            rate = (recv[name] - ref.received[name]) * NS_PER_S / (ros_ns - ref.ros_ns)
            self.rates_hz[name] = rate
            rates.append(f"{name} {rate:.0f} Hz")
            if rate < self.min_rate_fraction * hz:
                issues.append((WARN, f"{name} at {rate:.0f} Hz, expected {hz:g} Hz"))
        base = ref.rejected if ref is not None else {}
        new = {k: v - base.get(k, 0) for k, v in rej.items() if v - base.get(k, 0) > 0}
        if new:
            total = sum(new.values())
            kinds = ", ".join(f"{k} {v}" for k, v in sorted(new.items()))
            issues.append((WARN, f"rejected {total} message{'s' if total != 1 else ''} in the "
                                 f"last {self.window_s:g} s ({kinds})"))
        if issues:
            level = max(lv for lv, _ in issues)
            ordered = sorted(issues, key=lambda i: -i[0])
            return level, "; ".join(m for _, m in ordered)
        waiting = [n for n in self.expected_hz if recv[n] == 0 and n not in done]
        detail = rates + ([f"no message yet on {', '.join(waiting)}"] if waiting else [])
        return OK, state + (f" ({', '.join(detail)})" if detail else "")


class DropoutWatch:
    """Whether a RINS stopped on an encoder drop-out, from two counters sampled over time.

    A drop-out longer than the gap limit leaves every later reading rejected
    (``encoder_gap``) while the accepted encoder front stands still: the navigation cannot
    go on. A single stray reading far ahead is also rejected, but the front keeps moving;
    that is a WARN (a rejection), not a stop.
    """

    def __init__(self) -> None:
        self._front: int | None = None
        self._gap_at_front = 0
        self.stopped = False

    def update(self, front: int, gap_rejects: int) -> bool:
        """Sample the accepted front (last accepted reading index) and the gap rejections."""
        if front != self._front:
            self._front, self._gap_at_front, self.stopped = front, gap_rejects, False
        elif gap_rejects > self._gap_at_front:
            self.stopped = True
        return self.stopped
