"""The pose fan-out: a broadcast pose handed to all its hosted swarm-mates at once (`FlsCore.deliver_pose`, one array
operation per field over the swarm's `SwarmRows`) against the same pose handed to each receiver in turn (`handle`, as
the kernel does when a flight log is written). Both give the same run (tests/sim/test_simulator.py); this prints the
process time of each over the same simulation, in one process, and their ratio.

    .venv/bin/python bench/bench_pose_fanout.py [--duration 10] [--sensor none]
"""

from __future__ import annotations

import argparse
import os
import time

from bench_simulator import skateboard

from agent.config import CoreConfig, WorldConfig
from orchestrator.simulate import SimConfig, Simulation


def timed(plan, sensor: str, duration: float, batched: bool) -> tuple[float, int]:
    sim = Simulation(plan, CoreConfig.for_sensor(sensor), WorldConfig(sensor=sensor), SimConfig(duration_s=duration),
                     None)
    sim.kernel.batch_poses = batched
    t0 = time.process_time()
    summary = sim.run()
    return time.process_time() - t0, summary.messages


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="virtual seconds of the skateboard (default 10)")
    parser.add_argument("--sensor", default="none", help="sensor model (default none, the exact sensor)")
    args = parser.parse_args()
    plan = skateboard()
    one_by_one, messages_a = timed(plan, args.sensor, args.duration, batched=False)
    batched, messages_b = timed(plan, args.sensor, args.duration, batched=True)
    assert messages_a == messages_b, "the two deliveries must give the same run"
    print(f"skateboard {plan.fls_count} FLSs, ISR, sensor {args.sensor}, {args.duration:g} virtual s, "
          f"{messages_b} messages: one by one {one_by_one:.2f} s, batched {batched:.2f} s of process time, "
          f"ratio {one_by_one / batched:.2f}x (load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
