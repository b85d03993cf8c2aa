"""Who listens to which swarm's messages: the runtime's registry of SwarMer swarm ids.

A core changes its swarm id when it merges or thaws; with Zenoh it would move its subscription to
`swarmer/swarm/<sid>/**`. The registry is that subscription table for the in-process bus: the cores write their own
entry (through `SwarmerCore.sid`), the router reads it, nothing else touches it.
"""

from __future__ import annotations


class SwarmMembers:
    def __init__(self) -> None:
        self._members: dict[int, set[int]] = {}

    def join(self, fid: int, sid: int) -> None:
        self._members.setdefault(sid, set()).add(fid)

    def move(self, fid: int, old: int, new: int) -> None:
        if old == new:
            return
        group = self._members.get(old)
        if group is not None:
            group.discard(fid)
            if not group:
                del self._members[old]
        self.join(fid, new)

    def of(self, sid: int) -> set[int]:
        return self._members.get(sid, set())

    def by_fid(self) -> dict[int, int]:
        """Every registered FLS's swarm id (the networked node reports them to the hub, agent.swarmer.network)."""
        return {fid: sid for sid, group in self._members.items() for fid in group}
