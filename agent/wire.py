"""What rides beside a payload on Zenoh: the sender's publish time, as an 8-byte little-endian attachment (Unix ns).

The recorder logs it as the MCAP `publish_time`; a sample without a valid one is logged with its receive time.
"""

from __future__ import annotations

import time

_SIZE = 8


def publish_time_attachment(now_ns: int | None = None) -> bytes:
    """The attachment to send with a sample published now (or at `now_ns`)."""
    return (time.time_ns() if now_ns is None else now_ns).to_bytes(_SIZE, "little", signed=False)


def publish_ns_of(attachment: bytes | None, fallback_ns: int) -> int:
    """The publish time a sample's attachment carries, or `fallback_ns` if it has none or a malformed one."""
    if attachment is None or len(attachment) != _SIZE:
        return fallback_ns
    return int.from_bytes(attachment, "little", signed=False)
