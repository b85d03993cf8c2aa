"""Injected radio loss for networked agents (`agent --loss P`): each FLS-to-FLS message is lost for each hosted
receiver with probability P, so a networked show can be flown under the loss `hub simulate --loss P` models.

Only what one FLS says to another over the air is lost: poses, FOLLOWs and notifies, whether they arrive from other
processes or from FLSs of the same process (which Zenoh never carries: agent.node hands them over directly).
The emulated physics (`world/`) and the hub's commands are not radio and always arrive. The draws come from one
generator seeded by the show's seed and the process's lowest FLS id (`LOSS_STREAM`), recorded in the agent's report.
"""

from __future__ import annotations

import numpy as np

from agent.protocol import Follow, Message, Notify, Pose

# Spawn keys: FLS k's dead reckoning (k,), its camera (0, k), the simulator's bus (1, 0); a process's loss (2, lowest).
LOSS_STREAM = 2
DROPPED = "loss (injected)"


class ReceiveLoss:
    """Decides, sample by sample, whether an injected loss eats a received message."""

    def __init__(self, probability: float, seed: int, first_fid: int) -> None:
        if not 0.0 <= probability < 1.0:
            raise ValueError(f"loss {probability}: expected a probability in [0, 1)")
        self.probability = probability
        self.seed_key = (seed, LOSS_STREAM, first_fid)
        self._rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(LOSS_STREAM, first_fid)))

    def keep(self, message: Message, receivers: list[int]) -> list[int]:
        """The `receivers` that get `message`: each loses an FLS-to-FLS message with the probability, one draw per
        receiver (as the simulator's bus); the other messages reach everybody."""
        if self.probability <= 0.0 or not isinstance(message, (Pose, Follow, Notify)):
            return receivers
        kept = self._rng.random(len(receivers)) >= self.probability
        return [fid for fid, k in zip(receivers, kept, strict=True) if k]

    def as_dict(self) -> dict[str, object]:
        seed, stream, first = self.seed_key
        return {"probability": self.probability, "seed": seed, "spawn_key": [stream, first]}
