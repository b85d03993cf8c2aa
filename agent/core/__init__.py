"""The FLS core (sans-IO): `states.py` (phases and transitions, read first), `fls.py` (the core), `swarm_view.py`
(what an FLS knows of its swarm). Techniques live in agent/techniques, the named rules in agent/rules."""

from agent.config import CoreConfig, WorldConfig
from agent.core.fls import FlsCore
from agent.core.states import UNKNOWN_CORRECTION, Look, Phase

__all__ = ["UNKNOWN_CORRECTION", "CoreConfig", "FlsCore", "Look", "Phase", "WorldConfig"]
