"""MAVLink commands (COMMAND_LONG) sent until their effect is seen, as the bridge core engages a vehicle.

A command is re-sent with exponential backoff (``ack_timeout_s`` · 2^k, at most ``max_backoff_s``) until
the telemetry shows its effect: an ACK only says the autopilot took it, and ArduPilot, booting, may drop
it. An accepted command is asked again only after ``max_backoff_s`` (or never, a takeoff); a refused one
gives its reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

CMD_ARM, CMD_SET_MODE, CMD_TAKEOFF, CMD_MESSAGE_INTERVAL = 400, 176, 22, 511
ACK_ACCEPTED, ACK_IN_PROGRESS = 0, 5
ACK_NAMES = {0: "accepted", 1: "temporarily rejected", 2: "denied", 3: "unsupported", 4: "failed",
             5: "in progress", 6: "cancelled"}


@dataclass
class PendingCommand:
    command: int
    params: tuple[float, ...]
    repeat_after_accept: bool = True  # False: an accepted command is never sent again (a takeoff)
    attempts: int = 0
    next_send: float = -math.inf
    result: int | None = None


class CommandRetry:
    """The one command the engagement waits on, and its retries."""

    def __init__(self, ack_timeout_s: float, max_backoff_s: float) -> None:
        self.ack_timeout_s, self.max_backoff_s = ack_timeout_s, max_backoff_s
        self.pending: PendingCommand | None = None

    def attempts(self) -> int:
        return 0 if self.pending is None else self.pending.attempts

    def send(self, mav, target: tuple[int, int], command: int, params: tuple[float, ...], now: float,
             repeat_after_accept: bool = True) -> None:
        """Send ``command`` if it is new or its retry is due (a different command replaces the pending one)."""
        p = self.pending
        if p is None or p.command != command:
            p = self.pending = PendingCommand(command, params, repeat_after_accept)
        if now < p.next_send:
            return
        full = (tuple(params) + (0.0,) * 7)[:7]
        mav.command_long_send(*target, command, min(p.attempts, 255), *full)
        p.attempts += 1
        p.next_send = now + min(self.ack_timeout_s * 2 ** (p.attempts - 1), self.max_backoff_s)

    def on_ack(self, command: int, result: int, now: float) -> str | None:
        """A COMMAND_ACK: None when accepted (or for another command), else why it was refused."""
        p = self.pending
        if p is None or command != p.command:
            return None
        p.result = int(result)
        if p.result in (ACK_ACCEPTED, ACK_IN_PROGRESS):
            # accepted: its effect shows in the telemetry; ask again only if it has not after a while
            p.next_send = now + self.max_backoff_s if p.repeat_after_accept else math.inf
            return None
        return f"command {p.command} {ACK_NAMES.get(p.result, p.result)}"

    def clear(self) -> None:
        self.pending = None
