"""The FLS core's states and the transitions between them: read this first.

An FLS is in one `Phase` of its show. Orthogonal to the phase, two facets say what its hardware is doing: its body is
still or flying (`FlsCore.moving`, from a `Move` until `MoveFinished`), and its camera is idle or taking a frame for
one purpose (`FlsCore.looking`, a `Look`, from a `MeasureBatch` until its `MeasuredBatch`). A few intents remember
what to do once the body lands (`pending_localize`, `pending_follow`, `after_move_notify`).

    IDLE ──Started──▶ DEPLOYING ──MoveFinished──▶ LOCALIZING ◀──────────────┐
                      (fly from the dispatcher      │ reference waiting mode:  │ the primary's FOLLOW with stop,
                       to the target)               │ converged after the      │ or (primary) its own inter-swarm
                                                    ▼ 5-move count           │ step
                                                  WAITING ───────────────────┘

Events each phase handles (any other event is ignored, never an error):
    IDLE        Started; messages, as in DEPLOYING (a node starts its cores one by one at the dispatch rate, so
                swarm-mates already flying are heard before one's own start)
    DEPLOYING   MoveFinished; messages (poses are remembered, a FOLLOW is kept for after landing, a notify is noted)
    LOCALIZING  every event: timers, messages, camera frames, move ends (technique.py: who localizes when)
    WAITING     as LOCALIZING, but a localization is the technique's inter-swarm step (`Technique.waiting_round`)
"""

from __future__ import annotations

from enum import Enum


class Phase(Enum):
    IDLE = "idle"
    DEPLOYING = "deploying"
    LOCALIZING = "localizing"
    WAITING = "waiting"


class Look(Enum):
    """What the camera frame being taken is for."""

    INTRA_TREE = "intra_tree"  # paper: my edge to my parent, fallback mates, astray mates, my primary's anchor
    INTRA_REF = "intra_ref"  # reference: every swarm-mate heard
    INTER = "inter"  # primary: my anchor
    LANDMARKS = "landmarks"  # primary: FLSs of the swarms above mine near me, my anchor out of sight (rule "landmarks")
    RSF_PARENT = "rsf_parent"  # RSF: my turn: my parent (`rsf_placed`: placed swarm-mates, then astray ones to tell)
    RSF_SIGHT = "rsf_sight"  # RSF: a primary's frame of its astray swarm-mates, to tell them where it sees them


IN_SHOW = (Phase.LOCALIZING, Phase.WAITING)  # at the target: localizing continuously
UNKNOWN_CORRECTION = -1.0  # the correction an FLS reports when it related itself to nobody

TRANSITIONS: dict[tuple[Phase, str], Phase] = {
    (Phase.IDLE, "started"): Phase.DEPLOYING,
    (Phase.DEPLOYING, "landed"): Phase.LOCALIZING,
    (Phase.LOCALIZING, "converged"): Phase.WAITING,
    (Phase.WAITING, "converged"): Phase.WAITING,  # without `stop_intra_when_converged` it keeps localizing
    (Phase.WAITING, "released"): Phase.LOCALIZING,
}


def transition(phase: Phase, trigger: str) -> Phase:
    """The phase after `trigger` in `phase`; ValueError for a transition the table does not have (a core bug)."""
    try:
        return TRANSITIONS[(phase, trigger)]
    except KeyError:
        raise ValueError(f"no transition from {phase.value} on {trigger!r}") from None
