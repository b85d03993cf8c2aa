"""Rule "retries" (option `retries`, first back-off `retry_s`): a lost pose or FOLLOW is sent again.

Under message loss the last word an FLS said is what its swarm-mates most need: a pose that announces a move (its
`motion`) tells them its edge changed, a primary's FOLLOW moves the whole swarm. So the core keeps the last pose and the
last FOLLOW it sent and sends each again, unchanged (same `seq`, same epoch; a pose counts its copies in `resent`),
after `retry_s`, then twice that, `retries` times; a newer one replaces it. Receivers make the copies harmless: a pose
whose `seq` is not newer than the last one heard from its sender is ignored, a FOLLOW of an epoch already flown is
ignored (FlsCore), so no correction is applied twice. Off (0) by default: a lossless show then sends exactly what it
sent before this rule.
"""

from __future__ import annotations

from dataclasses import replace

from agent.events import Publish, StartTimer
from agent.protocol import Message, Pose


class Retry:
    """One slot: the message to send again, how many more times, and after how long."""

    def __init__(self, timer: str, retries: int, first_s: float) -> None:
        self.timer = timer
        self.retries = retries
        self.first_s = first_s
        self.message: Message | None = None
        self.left = 0
        self.delay_s = first_s

    def arm(self, message: Message) -> list[StartTimer]:
        """`message` was just sent: send it again later (replacing what was pending; with retries off, nothing is
        pending any more: rule "heard loss" turns them on and off, and an older copy must never follow a newer one)."""
        if self.retries <= 0:
            self.message = None
            return []
        self.message, self.left, self.delay_s = message, self.retries, self.first_s
        return [StartTimer(self.timer, self.delay_s)]

    def fire(self) -> list[Publish | StartTimer]:
        """The back-off passed: the copy, and the next timer while retries are left."""
        if self.message is None or self.left <= 0:
            return []
        self.left -= 1
        if isinstance(self.message, Pose):  # a copy says it is one (its delay since `at` includes the back-offs)
            self.message = replace(self.message, resent=self.message.resent + 1)
        out: list[Publish | StartTimer] = [Publish(self.message)]
        if self.left > 0:
            self.delay_s *= 2.0
            out.append(StartTimer(self.timer, self.delay_s))
        else:
            self.message = None
        return out
