"""The show's configuration, defined once: technique, sensing, reference mode, lens, seed and core options.

`hub simulate` and `hub serve` take the same flags for it (`add_show_arguments`, `from_args`), so the same experiment
runs simulated or networked by swapping one word; the hub serves it in `plan/meta` and every agent host flies with it,
so agent hosts on several machines cannot silently run different experiments. `ShowConfig.core_config()` and
`.world()` are the one place that turns it into the core's and the emulated world's options. An agent's own flags
(--sensor, --reference-mode, --lens, --seed) are overrides: each one that differs from the hub's value is reported in
one warning line naming the flag and both values. Values from the network are validated here (an unknown sensor or
lens, a negative seed, a core option that does not exist: `InvalidShowConfig`, which the agent counts and drops like
any bad message).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, fields, replace

from agent.body import DR_RNG_POLICIES
from agent.config import SENSORS, TECHNIQUES, CoreConfig, WorldConfig, with_options
from agent.protocol import PlanMeta
from sensing.cameras import get_camera
from swarical.errors import UserError


class InvalidShowConfig(ValueError):
    """A show configuration value nobody can fly with (the reason names the field and the value)."""


@dataclass(frozen=True)
class ShowConfig:
    """technique: hc, isr or rsf; sensor: emulated camera's sensor model (agent.config.SENSORS); reference_mode: the
    public reference's rules, 8 cm visibility and shared dead-reckoning draws; lens: the camera preset or
    calibration file the sensor models; seed: the show's seed (dead reckoning and camera draws of FLS `fid` come
    from streams keyed by seed and fid); core: `NAME=VALUE` options of the core; sight_m: see nothing farther (None:
    the mode's default); anchor_sight_m: a primary sees its anchor within this (None: 29 cm in reference mode,
    otherwise no exception); dr_rng: dead-reckoning draws (None: the mode's default). Technique swarmer
    (agent.swarmer) ignores the core options."""

    technique: str = "isr"
    sensor: str = WorldConfig().sensor
    reference_mode: bool = False
    lens: str = "wide"
    seed: int = 0
    core: tuple[str, ...] = ()
    sight_m: float | None = None
    anchor_sight_m: float | None = None
    dr_rng: str | None = None

    def __post_init__(self) -> None:
        if self.technique not in TECHNIQUES:
            raise InvalidShowConfig(f"technique {self.technique!r}: expected one of {', '.join(TECHNIQUES)}")
        if self.sensor not in SENSORS:
            raise InvalidShowConfig(f"sensor {self.sensor!r}: expected one of {', '.join(SENSORS)}")
        if self.seed < 0:
            raise InvalidShowConfig(f"seed {self.seed}: expected a non-negative integer")
        if self.sight_m is not None and not self.sight_m > 0:
            raise InvalidShowConfig(f"sight {self.sight_m:g}: expected a positive number of metres")
        if self.anchor_sight_m is not None and not self.anchor_sight_m > 0:
            raise InvalidShowConfig(f"anchor-sight {self.anchor_sight_m:g}: expected a positive number of metres")
        if self.dr_rng is not None and self.dr_rng not in DR_RNG_POLICIES:
            raise InvalidShowConfig(f"dr-rng {self.dr_rng!r}: expected one of {', '.join(DR_RNG_POLICIES)}")
        try:
            get_camera(self.lens)
        except UserError as exc:
            raise InvalidShowConfig(f"lens: {exc}") from None
        try:
            self.core_config()
        except ValueError as exc:
            raise InvalidShowConfig(str(exc).removeprefix("--")) from None

    def core_config(self) -> CoreConfig:
        """The options every FLS core of this show runs with."""
        base = (CoreConfig.reference(self.technique, sensor_error=self.sensor != "none") if self.reference_mode
                else CoreConfig.for_sensor(self.sensor, self.technique))
        return with_options(base, list(self.core))

    def world(self) -> WorldConfig:
        """The emulated physics this configuration flies with."""
        world = WorldConfig.reference(self.sensor) if self.reference_mode else WorldConfig(sensor=self.sensor)
        if self.dr_rng is not None:
            world = replace(world, dr_rng=self.dr_rng)
        if self.sight_m is not None:
            world = replace(world, visibility_m=self.sight_m)
        if self.anchor_sight_m is not None:
            world = replace(world, anchor_visibility_m=self.anchor_sight_m)
        return world

    def meta_fields(self) -> dict[str, object]:
        """The `PlanMeta` fields that carry this configuration."""
        return {"technique": self.technique, "sensor": self.sensor, "reference_mode": self.reference_mode,
                "lens": self.lens, "seed": self.seed, "core_options": ",".join(self.core),
                "sight_m": self.sight_m or 0.0, "anchor_sight_m": self.anchor_sight_m or 0.0,
                "dr_rng": self.dr_rng or ""}

    def as_dict(self) -> dict[str, object]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def manifest(self) -> dict[str, str]:
        """The recorder's manifest entries (strings, as every manifest value)."""
        return {name: ",".join(value) if isinstance(value, tuple) else str(value)
                for name, value in self.as_dict().items()}


FLAGS = {"sensor": "--sensor", "reference_mode": "--reference-mode", "lens": "--lens", "seed": "--seed"}
SHOW_FIELDS = tuple(FLAGS)  # the configuration an agent's flags may override


def add_show_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of a show's configuration, the same for `hub simulate` and `hub serve`."""
    show = parser.add_argument_group("the show's configuration (simulated or flown, the same flags)")
    show.add_argument("--technique", choices=TECHNIQUES, default="isr", help="localization technique (default isr)")
    show.add_argument("--sensor", choices=SENSORS, default="none",
                      help="cameras' sensor model: none (exact), reference (+1.13537 %%) or model (docs/SENSING.md) "
                           "(default none)")
    show.add_argument("--reference-mode", action="store_true",
                      help="behave as the public reference implementation: visible-neighbour averaging within 8 cm, "
                           "5-move convergence, HC's 3 rounds, 0.5 s tick, shared dead-reckoning draws per move index "
                           "(one named departure: a primary sees its anchor within 29 cm, see --anchor-sight)")
    show.add_argument("--lens", help="the camera the sensor models: preset or calibration file (default: the plan's)")
    show.add_argument("--seed", metavar="N", type=int, default=0,
                      help="seed of every random draw: each FLS draws dead reckoning and camera error from its own "
                           "stream of it (default 0)")
    show.add_argument("--core", metavar="NAME=VALUE", action="append", default=[],
                      help="set one option of the FLS core (agent/config.py CoreConfig), e.g. --core "
                           "quiet_tick_max_s=0.5 for the paper's 500 ms tick; repeatable")
    show.add_argument("--sight", metavar="M", type=float,
                      help="see swarm-mates and anchors only within M metres (default: 0.08 in --reference-mode, "
                           "the reference's SWEET_RANGE[1]; 0.29, the wide camera's range, otherwise)")
    show.add_argument("--anchor-sight", metavar="M", type=float,
                      help="a primary sees its anchor within M metres even where --sight is shorter (default 0.29: "
                           "in --reference-mode a named departure from the reference's 8 cm, which strands subtrees; "
                           "0.08 gives the literal rule)")
    show.add_argument("--dr-rng", choices=DR_RNG_POLICIES,
                      help="dead-reckoning draws (default: independent; shared in --reference-mode)")


def from_args(args: argparse.Namespace, plan_lens: str) -> ShowConfig:
    """The configuration the flags of `add_show_arguments` give; `UserError` naming the flag if one is wrong."""
    try:
        return ShowConfig(technique=args.technique, sensor=args.sensor, reference_mode=args.reference_mode,
                          lens=plan_lens if args.lens is None else args.lens, seed=args.seed, core=tuple(args.core),
                          sight_m=args.sight, anchor_sight_m=args.anchor_sight, dr_rng=args.dr_rng)
    except InvalidShowConfig as exc:
        raise UserError(f"--{exc}") from None


def from_meta(meta: PlanMeta) -> ShowConfig:
    """The hub's configuration in its `plan/meta`; `InvalidShowConfig` if a value is unknown or out of range."""
    return ShowConfig(technique=meta.technique, sensor=meta.sensor, reference_mode=meta.reference_mode,
                      lens=meta.lens, seed=meta.seed,
                      core=tuple(o for o in meta.core_options.split(",") if o),
                      sight_m=meta.sight_m or None, anchor_sight_m=meta.anchor_sight_m or None,
                      dr_rng=meta.dr_rng or None)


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
