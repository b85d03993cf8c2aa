"""SwarMer (issue 9, docs/SWARMER.md): swarms formed online by merging and thawing, as one more core on the same
runtime kernel as the Swarical techniques."""

from agent.swarmer.config import SwarmerConfig
from agent.swarmer.core import State, SwarmerCore

__all__ = ["State", "SwarmerConfig", "SwarmerCore"]
