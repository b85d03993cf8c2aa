"""The show's sensing and behaviour, set once at the hub (`hub serve --sensor --reference-mode --lens --seed`).

The hub serves them in `plan/meta`; every agent host flies with them, so agent hosts on several machines cannot
silently run different experiments. An agent's own flags are overrides: each one that differs from the hub's value
is reported in one warning line naming the flag and both values. Values from the network are validated here (an
unknown sensor or lens, a negative seed: `InvalidShowConfig`, which the agent counts and drops like any bad message).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from agent.config import SENSORS, WorldConfig
from agent.protocol import PlanMeta
from sensing.cameras import get_camera
from swarical.errors import UserError


class InvalidShowConfig(ValueError):
    """A show configuration value nobody can fly with (the reason names the field and the value)."""


@dataclass(frozen=True)
class ShowConfig:
    """sensor: emulated camera's sensor model (agent.config.SENSORS); reference_mode: the public reference's rules,
    8 cm visibility and shared dead-reckoning draws; lens: the camera preset or calibration file the sensor models;
    seed: the show's seed (dead reckoning and camera draws of FLS `fid` come from streams keyed by seed and fid)."""

    sensor: str = WorldConfig().sensor
    reference_mode: bool = False
    lens: str = "wide"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.sensor not in SENSORS:
            raise InvalidShowConfig(f"sensor {self.sensor!r}: expected one of {', '.join(SENSORS)}")
        if self.seed < 0:
            raise InvalidShowConfig(f"seed {self.seed}: expected a non-negative integer")
        try:
            get_camera(self.lens)
        except UserError as exc:
            raise InvalidShowConfig(f"lens: {exc}") from None

    def world(self) -> WorldConfig:
        """The emulated physics this configuration flies with."""
        return WorldConfig.reference(self.sensor) if self.reference_mode else WorldConfig(sensor=self.sensor)

    def as_dict(self) -> dict[str, str | bool | int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def manifest(self) -> dict[str, str]:
        """The recorder's manifest entries (strings, as every manifest value)."""
        return {name: str(value) for name, value in self.as_dict().items()}


FLAGS = {"sensor": "--sensor", "reference_mode": "--reference-mode", "lens": "--lens", "seed": "--seed"}
SHOW_FIELDS = tuple(FLAGS)  # the PlanMeta fields that carry the configuration, and the manifest entries


def from_meta(meta: PlanMeta) -> ShowConfig:
    """The hub's configuration in its `plan/meta`; `InvalidShowConfig` if a value is unknown or out of range."""
    return ShowConfig(sensor=meta.sensor, reference_mode=meta.reference_mode, lens=meta.lens, seed=meta.seed)


def with_overrides(hub: ShowConfig, overrides: dict[str, object]) -> tuple[ShowConfig, list[str]]:
    """`hub` with the agent's flags applied (None: not given) and one warning line per flag that changes a value."""
    given = {name: value for name, value in overrides.items() if value is not None}
    warnings = [f"warning: {FLAGS[name]} {_show(value)} overrides the hub's {_show(getattr(hub, name))} for this "
                f"agent's FLSs" for name, value in given.items() if value != getattr(hub, name)]
    try:
        return replace(hub, **given), warnings
    except InvalidShowConfig as exc:
        raise UserError(f"--{exc}") from None  # the message starts with the field: "--sensor 'x': ..."


def _show(value: object) -> str:
    return repr(value) if isinstance(value, str) else str(value)
