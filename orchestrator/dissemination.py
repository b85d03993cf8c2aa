"""The hub's plan service: answers `plan/meta` with the plan summary, `plan/fls/<fid>` with that FLS's assignment,
`plan/swarm/<sid>` with the assignment of the swarm's first member (its `members` name the swarm, for `agent
--swarms`) and `plan/file` with the plan file's bytes (for a recorder to attach).

Each FLS asks for its own slice only, so an agent host of 200 FLSs moves 200 small replies, not the plan. A query for
an id the plan does not have, or a malformed key, gets an error reply saying why (the agent turns it into a clear
message) and is counted.
"""

from __future__ import annotations

from collections.abc import Callable

from agent import keys
from agent.protocol import Assignment, PlanMeta, encode


class Dissemination:
    """Start/stop component: one queryable on `swarical/<show>/plan/**`."""

    def __init__(self, session, show: str, meta: PlanMeta, plan_bytes: bytes, fls_count: int,
                 assignment_of: Callable[[int], Assignment], first_member_of: Callable[[int], int]) -> None:
        """`first_member_of(sid)`: an FLS of swarm sid (sids are 0..meta.swarms - 1)."""
        self._first_member_of = first_member_of
        self._swarms = meta.swarms
        self._session = session
        self._show = show
        self._meta = encode(meta)
        self._plan_bytes = plan_bytes
        self._fls_count = fls_count
        self._assignment_of = assignment_of
        self._cache: dict[int, bytes] = {}
        self._queryable = None
        self.answered = 0
        self.refused = 0

    def start(self) -> None:
        self._queryable = self._session.declare_queryable(f"{keys.show_prefix(self._show)}/plan/**", self._on_query)

    def stop(self) -> None:
        if self._queryable is not None:
            self._queryable.undeclare()
            self._queryable = None

    def _on_query(self, query) -> None:
        key = str(query.key_expr)
        if key == keys.plan_meta(self._show):
            query.reply(key, self._meta)
            self.answered += 1
            return
        if key == keys.plan_file(self._show):
            query.reply(key, self._plan_bytes)
            self.answered += 1
            return
        swarm_head = f"{keys.show_prefix(self._show)}/plan/swarm/"
        if key.startswith(swarm_head):
            sid_text = key[len(swarm_head):]
            if not sid_text.isdigit() or int(sid_text) >= self._swarms:
                self.refused += 1
                query.reply_err(f"unknown swarm {sid_text!r}: this show's plan has swarms 0-{self._swarms - 1}"
                                .encode())
                return
            key_fid = self._first_member_of(int(sid_text))
            self._reply_assignment(query, key, key_fid)
            return
        head = f"{keys.show_prefix(self._show)}/plan/fls/"
        fid_text = key[len(head):] if key.startswith(head) else ""
        if not fid_text.isdigit() or int(fid_text) >= self._fls_count:
            self.refused += 1
            query.reply_err(f"unknown FLS {fid_text or key!r}: this show's plan has FLS ids 0-{self._fls_count - 1}"
                            .encode())
            return
        self._reply_assignment(query, key, int(fid_text))

    def _reply_assignment(self, query, key: str, fid: int) -> None:
        payload = self._cache.get(fid)
        if payload is None:
            payload = self._cache[fid] = encode(self._assignment_of(fid))
        query.reply(key, payload)
        self.answered += 1
