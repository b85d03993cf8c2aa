"""The localization techniques (paper section 4), one strategy each behind `Technique` (base.py)."""

from __future__ import annotations

from agent.techniques.base import Technique
from agent.techniques.hc import HighestConfidence
from agent.techniques.isr import InterSwarmRounds
from agent.techniques.rsf import RandomSwarmFollower

TECHNIQUES: dict[str, type[Technique]] = {"hc": HighestConfidence, "isr": InterSwarmRounds,
                                          "rsf": RandomSwarmFollower}


def make_technique(name: str) -> Technique:
    """A fresh strategy object for one core (techniques keep per-FLS state, e.g. HC's round count)."""
    return TECHNIQUES[name]()


__all__ = ["TECHNIQUES", "Technique", "make_technique"]
