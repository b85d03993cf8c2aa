"""Rule "hold at the parent" (option `search_holds_at_parent`)."""

from __future__ import annotations


def searches_on(astray: bool, moving: bool, sees_parent: bool, holds: bool) -> bool:
    """Whether an FLS flies its height search's next step: astray and at rest, unless (rule on, `holds`) its frame saw
    its parent. The height it searched to brought the parent into view: leaving it loses the parent again, and every
    search step adds dead-reckoning drift sideways. It flies the correction that frame gives instead, though nothing
    it sees relates it to its primary yet (measured under load, where views lag: docs/REPRODUCTION.md section 7)."""
    return astray and not moving and not (holds and sees_parent)
