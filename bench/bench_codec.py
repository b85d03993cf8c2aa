"""Wire codec: msgpack-python (the codec before) against msgspec's msgpack (agent.protocol now), in one process.

Run from the repository root: `.venv/bin/python bench/bench_codec.py [--loops 20000] [--repeat 5]` (msgpack is a test
dependency). For every message kind it prints the bytes on the wire (and whether both write identical bytes), then the
best-of-`repeat` microseconds per call, msgpack / msgspec, with the ratio (> 1: msgspec faster), of
  - raw encode and decode: the message's map to bytes and back (msgpack.packb/unpackb vs msgspec's Encoder/Decoder);
  - the whole `protocol.encode` / `protocol.decode` (decode includes the field validation) with either codec plugged
    in (the msgpack one is the code before the switch).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import timeit
from collections.abc import Iterator
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import msgpack

from agent import protocol
from agent.protocol import Assignment, Control, Follow, Notify, PlanMeta, Pose, Status, World


def sample_messages() -> list[protocol.Message]:
    """One message of each kind, sized as in a show (a 50-FLS swarm's assignment, a pose with two sightings)."""
    members = tuple(range(100, 150))
    return [
        Pose(src=3, seq=1, sid=0, parent=2, rel=(0.01, -0.02, 0.07), epoch=4, correction_m=0.0012,
             motion=(0.001, 0.0, -0.002), sighted_fids=(7, 9),
             sighted_vectors=((0.05, 0.01, 0.0), (-0.06, 0.02, 0.01))),
        Pose(src=0, seq=9, sid=0, parent=-1, rel=None, epoch=0),
        Notify(src=5, seq=2, dest=7, scope="inter"),
        Follow(src=5, seq=3, sid=2, vector=(0.001, 0.0, -0.002), stop=True, epoch=1),
        Status(src=8, seq=4, state="localizing", correction_m=0.0012, moves=3, distance_m=3.2),
        World(src=8, seq=123456, position=(1.0, 2.0, 0.5), moving=False),
        Control(src=-1, seq=1, cmd="deploy", technique="isr", rate_hz=10.0),
        PlanMeta(src=-1, seq=0, show="demo", fls=1412, swarms=28, digest="ab" * 32, technique="isr"),
        Assignment(src=-1, seq=0, fid=104, sid=1, target=(0.1, 0.2, 0.3), dark=False, parent=103, children=(105, 106),
                   anchor=-1, anchor_target=None, anchored=(9,), camera="side", members=members,
                   member_targets=tuple((0.01 * i, 0.2, 0.3) for i in range(50)),
                   member_parents=(-1, *members[:-1]), dispatcher=(0.0, 0.0, 0.0), dispatch_index=4),
    ]


def best_us(fn, loops: int, repeat: int) -> float:
    return min(timeit.repeat(fn, number=loops, repeat=repeat)) / loops * 1e6


class _Msgpack:
    """msgpack-python with the options agent.protocol used before msgspec."""

    @staticmethod
    def encode(body: dict) -> bytes:
        return msgpack.packb(body, use_bin_type=True)

    @staticmethod
    def decode(payload: bytes):
        return msgpack.unpackb(payload, raw=False, strict_map_key=True)


@contextlib.contextmanager
def msgpack_codec() -> Iterator[None]:
    """agent.protocol as it was: msgpack-python packs and unpacks (validation unchanged)."""
    saved = protocol._ENCODER, protocol._DECODER
    protocol._ENCODER = protocol._DECODER = _Msgpack
    try:
        yield
    finally:
        protocol._ENCODER, protocol._DECODER = saved


def _pair(a: float, b: float) -> str:
    return f"{a:.2f} / {b:.2f} ({a / b:.2f}×)"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loops", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    try:
        import msgspec
    except ImportError:
        print("bench_codec: error: needs msgspec (pip install msgspec)", file=sys.stderr)
        return 2
    spec_encoder, spec_decoder = msgspec.msgpack.Encoder(), msgspec.msgpack.Decoder()
    print(f"msgpack {'.'.join(map(str, msgpack.version))}, msgspec {msgspec.__version__}, "
          f"{args.loops} loops, best of {args.repeat}; µs per call, msgpack / msgspec (ratio)")
    print("| kind | bytes | identical | raw encode | raw decode | protocol.encode | protocol.decode |")
    print("|---|---|---|---|---|---|---|")
    all_identical = True
    for message in sample_messages():
        wire = protocol.encode(message)
        mapping = msgpack.unpackb(wire, raw=False)
        with msgpack_codec():
            identical = protocol.encode(message) == wire == msgpack.packb(mapping, use_bin_type=True)
            old_enc = best_us(lambda m=message: protocol.encode(m), args.loops, args.repeat)
            old_dec = best_us(lambda w=wire: protocol.decode(w), args.loops, args.repeat)
        all_identical &= identical
        new_enc = best_us(lambda m=message: protocol.encode(m), args.loops, args.repeat)
        new_dec = best_us(lambda w=wire: protocol.decode(w), args.loops, args.repeat)
        raw_enc = (best_us(lambda m=mapping: msgpack.packb(m, use_bin_type=True), args.loops, args.repeat),
                   best_us(lambda m=mapping: spec_encoder.encode(m), args.loops, args.repeat))
        raw_dec = (best_us(lambda w=wire: msgpack.unpackb(w, raw=False, strict_map_key=True), args.loops, args.repeat),
                   best_us(lambda w=wire: spec_decoder.decode(w), args.loops, args.repeat))
        label = message.KIND + (" (no rel)" if isinstance(message, Pose) and message.rel is None else "")
        print(f"| {label} | {len(wire)} | {'yes' if identical else 'NO'} | {_pair(*raw_enc)} | "
              f"{_pair(*raw_dec)} | {_pair(old_enc, new_enc)} | {_pair(old_dec, new_dec)} |", flush=True)
    print(f"\nbytes identical for every kind: {'yes' if all_identical else 'NO'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
