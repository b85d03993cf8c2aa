"""The hub router's access control list, generated from a plan and who hosts which FLSs (Zenoh 1.x `access_control`).

Default deny. Subjects are matched by their certificate's common name (mutual TLS), one per role:
- `hub` (the hub as a client of a separate router, e.g. `zenohd` in docker): everything on the show's keys. The hub
  embedded in the router is its own local session and is not filtered at all.
- `recorder`, `viewer`: subscribe to everything and ask for `plan/meta` and `plan/file`; they publish nothing.
- `host-<NAME>`: publishes only keys that name one of its FLSs as the source (`world/<fid>`, `status/<fid>`,
  `swarm/<sid>/pose/<fid>`, the liveliness token `alive/<fid>`) and what its FLSs send to others, derived from the plan
  (a primary's `swarm/<sid>/follow`; `fls/<dest>/notify` for the primaries it anchors, its FLS-tree children and, for
  a primary, its own anchor; with hot standbys also what the roles a reserve may take send (any role: a reserve may
  cross over to another swarm), and notifies to every reserve); asks only for `plan/meta`, its own FLSs'
  `plan/fls/<fid>` and `plan/swarm/<sid>` of their swarms (`agent --swarms`), so the router drops a query for
  another host's assignment (no reply comes); answers the hub's `held/*` for its own FLSs only (`held/<fid>`).
Ingress rules say what a subject may send into the router; egress rules what the router may hand it (samples,
replies, liveliness tokens and the declarations that route them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from planner.plan import NO_FLS, Plan

HUB_CN = "hub"
RECORDER_CN = "recorder"
VIEWER_CN = "viewer"
HOST_CN_PREFIX = "host-"

ALL_MESSAGES = ("put", "delete", "declare_subscriber", "query", "declare_queryable", "reply", "liveliness_token",
                "declare_liveliness_subscriber", "liveliness_query")
# What the router may hand any member of the show: others' samples and tokens, and the declarations routing them.
RECEIVE_MESSAGES = ("put", "delete", "declare_subscriber", "declare_queryable", "liveliness_token")


def host_cn(name: str) -> str:
    return f"{HOST_CN_PREFIX}{name}"


def host_publish_keys(plan: Plan, prefix: str, fids: Sequence[int]) -> list[str]:
    """The data keys an agent host hosting `fids` may put on (sorted, each once)."""
    out: set[str] = set()
    for fid in fids:
        sid = int(plan.swarm[fid])
        out |= {f"{prefix}/world/{fid}", f"{prefix}/status/{fid}", f"{prefix}/swarm/{sid}/pose/{fid}"}
        dests = [int(d) for d in plan.children(fid)] + [int(d) for d in plan.anchored(fid)]
        if int(plan.parent[fid]) == NO_FLS:
            out.add(f"{prefix}/swarm/{sid}/follow")
            if int(plan.anchor[fid]) != NO_FLS:
                dests.append(int(plan.anchor[fid]))
        if plan.standby.any():  # hot standbys (issue 11): a reserve may take any role, of its swarm or (none left
            # there) of another, and notifies that went to a role go to whoever holds it
            reserves = np.flatnonzero(plan.standby)
            dests += [int(r) for r in reserves] if dests else []
            if plan.standby[fid]:
                roles = [int(m) for m in np.flatnonzero(~plan.standby)]
                out |= {k for k in host_publish_keys(plan, prefix, roles) if k.endswith(("/notify", "/follow"))}
                out |= {f"{prefix}/swarm/{other}/pose/{fid}" for other in range(plan.swarm_count)}
        out |= {f"{prefix}/fls/{d}/notify" for d in dests}
    return sorted(out)


def _rule(rule_id: str, flows: Sequence[str], messages: Sequence[str], key_exprs: Sequence[str]) -> dict:
    return {"id": rule_id, "permission": "allow", "flows": list(flows), "messages": list(messages),
            "key_exprs": list(key_exprs)}


def _reader_rules(rule_id: str, prefix: str, queries: Sequence[str]) -> list[dict]:
    """Rules every member of a show needs to hear it: subscribe to it all, receive it all, ask `queries`."""
    return [
        _rule(f"{rule_id} subscribes", ["ingress"], ["declare_subscriber"], [f"{prefix}/**"]),
        _rule(f"{rule_id} receives", ["egress"], RECEIVE_MESSAGES, [f"{prefix}/**"]),
        _rule(f"{rule_id} asks", ["ingress"], ["query"], queries),
        _rule(f"{rule_id} hears answers", ["egress"], ["reply"], queries),
    ]


def access_control(plan: Plan, show: str, hosts: Mapping[str, Sequence[int]]) -> dict:
    """The `access_control` block of the hub router's configuration. `show` may be `*` (any show name)."""
    prefix = f"swarical/{show}"
    meta, plan_file = f"{prefix}/plan/meta", f"{prefix}/plan/file"
    rules = [_rule("hub does everything", ["ingress", "egress"], ALL_MESSAGES, [f"{prefix}/**"])]
    subjects = [{"id": HUB_CN, "cert_common_names": [HUB_CN]}]
    policies = [{"rules": ["hub does everything"], "subjects": [HUB_CN]}]
    for reader in (RECORDER_CN, VIEWER_CN):
        reader_rules = _reader_rules(reader, prefix, [meta, plan_file])
        reader_rules.append(_rule(f"{reader} watches liveliness", ["ingress"],
                                  ["declare_liveliness_subscriber", "liveliness_query"], [f"{prefix}/alive/**"]))
        rules += reader_rules
        subjects.append({"id": reader, "cert_common_names": [reader]})
        policies.append({"rules": [r["id"] for r in reader_rules], "subjects": [reader]})
    for name, fids in hosts.items():
        cn = host_cn(name)
        swarms = sorted({int(plan.swarm[fid]) for fid in fids})
        host_rules = _reader_rules(cn, prefix, [meta, *(f"{prefix}/plan/swarm/{sid}" for sid in swarms),
                                                *(f"{prefix}/plan/fls/{fid}" for fid in fids)])
        host_rules += [
            _rule(f"{cn} publishes as its FLSs", ["ingress"], ["put"], host_publish_keys(plan, prefix, fids)),
            _rule(f"{cn} announces its FLSs", ["ingress"], ["liveliness_token"],
                  [f"{prefix}/alive/{fid}" for fid in fids]),
            # a restarted hub asks every host what its FLSs hold (issue 11, orchestrator.standby_roles)
            _rule(f"{cn} offers what its FLSs hold", ["ingress"], ["declare_queryable"], [f"{prefix}/held/*"]),
            _rule(f"{cn} is asked what its FLSs hold", ["egress"], ["query"], [f"{prefix}/held/*"]),
            _rule(f"{cn} says what its FLSs hold", ["ingress"], ["reply"], [f"{prefix}/held/{fid}" for fid in fids]),
        ]
        rules += host_rules
        subjects.append({"id": cn, "cert_common_names": [cn]})
        policies.append({"rules": [r["id"] for r in host_rules], "subjects": [cn]})
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
            "policies": policies}
