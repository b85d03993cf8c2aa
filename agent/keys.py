"""The Zenoh key space of a show: every key lives under `swarical/<show>/` (see docs/KEYSPACE.md)."""

from __future__ import annotations

from agent.protocol import (
    HUB_ID,
    Control,
    Fault,
    Flight,
    Follow,
    Message,
    Notify,
    Pose,
    Role,
    Status,
    SwarmerMessage,
    SwarmerSids,
    Takeover,
    World,
)

ROOT = "swarical"


def show_prefix(show: str) -> str:
    """`swarical/<show>`; a show name is one key chunk (no `/`, `*`, `$`, `?` or `#`)."""
    if not show or any(c in show for c in "/*$?#"):
        raise ValueError(f"show name {show!r}: expected one key chunk without / * $ ? #")
    return f"{ROOT}/{show}"


def plan_meta(show: str) -> str:
    return f"{show_prefix(show)}/plan/meta"


def plan_fls(show: str, fid: int) -> str:
    return f"{show_prefix(show)}/plan/fls/{fid}"


def plan_swarm(show: str, sid: int) -> str:
    """Queryable: the assignment of swarm `sid`'s first member, whose `members` name the whole swarm (for
    `agent --swarms`)."""
    return f"{show_prefix(show)}/plan/swarm/{sid}"


def swarm_everything(show: str, sid: int) -> str:
    """Everything of swarm `sid`: its members' poses and its FOLLOWs."""
    return f"{show_prefix(show)}/swarm/{sid}/**"


def plan_file(show: str) -> str:
    """The whole plan file's bytes (queryable; for recorders and viewers, never needed by an FLS)."""
    return f"{show_prefix(show)}/plan/file"


def control(show: str, cmd: str) -> str:
    return f"{show_prefix(show)}/control/{cmd}"


def swarm_pose(show: str, sid: int, fid: int) -> str:
    return f"{show_prefix(show)}/swarm/{sid}/pose/{fid}"


def swarm_follow(show: str, sid: int) -> str:
    return f"{show_prefix(show)}/swarm/{sid}/follow"


def notify(show: str, fid: int) -> str:
    return f"{show_prefix(show)}/fls/{fid}/notify"


def status(show: str, fid: int) -> str:
    return f"{show_prefix(show)}/status/{fid}"


def world(show: str, fid: int) -> str:
    return f"{show_prefix(show)}/world/{fid}"


def fault(show: str, fid: int) -> str:
    """The hub's `Fault` record of FLS `fid` (docs/KEYSPACE.md)."""
    return f"{show_prefix(show)}/fault/{fid}"


def takeover(show: str, fid: int) -> str:
    """The hub's `Takeover` record: a standby takes failed FLS `fid`'s role (docs/KEYSPACE.md)."""
    return f"{show_prefix(show)}/takeover/{fid}"


def role(show: str, fid: int) -> str:
    """The hub's `Role` record: FLS `fid`'s assignment as it stands after takeovers (docs/KEYSPACE.md)."""
    return f"{show_prefix(show)}/role/{fid}"


def held(show: str, fid: int | str) -> str:
    """Queryable, answered by the agent hosting FLS `fid` with its `Role` (`*`: every FLS; a restarted hub asks)."""
    return f"{show_prefix(show)}/held/{fid}"


def alive(show: str, fid: int) -> str:
    return f"{show_prefix(show)}/alive/{fid}"


SWARMER_SWARM_KINDS = ("waiting", "merge", "available")  # SwarMer messages to a swarm, not to one FLS


def swarmer(show: str, message: SwarmerMessage) -> str:
    """SwarMer's keys (issue 9): `swarmer/challenge/<src>` (to all within range), `swarmer/thaw` (the hub's),
    `swarmer/swarm/<sid>/<what>` (to swarm `sid`) and `swarmer/fls/<dest>/<what>` (to one FLS)."""
    base = f"{show_prefix(show)}/swarmer"
    if message.what == "init":
        return f"{base}/challenge/{message.src}"
    if message.what == "thaw":
        return f"{base}/thaw"
    if message.what in SWARMER_SWARM_KINDS:
        return f"{base}/swarm/{message.dest_sid}/{message.what}"
    return f"{base}/fls/{message.dest}/{message.what}"


def swarmer_sids(show: str, src: int) -> str:
    """An agent process's report of its FLSs' SwarMer swarm ids to the hub (`src`: its smallest fid)."""
    return f"{show_prefix(show)}/swarmer/sids/{src}"


def everything(show: str) -> str:
    return f"{show_prefix(show)}/**"


def key_for(show: str, message: Message) -> str:
    """The key an FLS or the hub publishes `message` on."""
    if isinstance(message, Pose):
        return swarm_pose(show, message.sid, message.src)
    if isinstance(message, Follow):
        return swarm_follow(show, message.sid)
    if isinstance(message, Notify):
        return notify(show, message.dest)
    if isinstance(message, Status):
        return status(show, message.src)
    if isinstance(message, World | Flight):
        return world(show, message.src)
    if isinstance(message, Control):
        return control(show, message.cmd)
    if isinstance(message, Fault):
        return fault(show, message.fid)
    if isinstance(message, Takeover):
        return takeover(show, message.failed)
    if isinstance(message, Role):
        return role(show, message.fid)
    if isinstance(message, SwarmerMessage):
        return swarmer(show, message)
    if isinstance(message, SwarmerSids):
        return swarmer_sids(show, message.src)
    raise ValueError(f"{message.KIND} messages are not published (they are query replies)")


def is_published_on(show: str, key: str, message: Message) -> bool:
    """Does `message` belong on `key` (sender, swarm, destination agree; control comes from the hub)? Receivers drop
    messages that fail this, so a forged or misrouted payload cannot pass for another FLS's."""
    if isinstance(message, Control | Fault | Takeover | Role) and message.src != HUB_ID:
        return False
    if isinstance(message, SwarmerMessage) and (message.what == "thaw") != (message.src == HUB_ID):
        return False
    try:
        return key == key_for(show, message)
    except ValueError:  # assignments and plan summaries are query replies, never published
        return False
