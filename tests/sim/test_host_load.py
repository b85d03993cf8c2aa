"""The simulator's model of loaded agent processes (`hub simulate --host-cost S`, agent.runtime.host_load): one
entry at a time per process at a cost per event, what falls due meanwhile waiting in line, a process's own messages
handed over at once."""

import json

import numpy as np
import pytest
from sim_helpers import two_swarm_plan

from agent.config import CoreConfig, WorldConfig
from agent.events import MessageReceived, Publish, Started, StartTimer
from agent.protocol import Notify
from agent.runtime.host_load import HostLoad
from agent.runtime.kernel import DELIVER, Kernel, VirtualClock
from orchestrator.cli import main
from orchestrator.simulate import SimConfig, Simulation


class Noting:
    """A core that notes when it handles what; at its start it starts a timer and, if told to, tells FLS `tell`."""

    config = None

    def __init__(self, tell: int | None = None) -> None:
        self.tell, self.seen = tell, []

    def handle(self, event):
        self.seen.append((type(event).__name__, event.now))
        if type(event) is not Started:
            return []
        out = [StartTimer("t", 0.5)]
        if self.tell is not None:
            out.append(Publish(Notify(src=0, seq=1, dest=self.tell, scope="internal")))
        return out


class ToTheDestination:
    """A transport that hands a Notify to its destination at once (as the simulator's bus does inside a process)."""

    def __init__(self, kernel: Kernel) -> None:
        self.kernel = kernel

    def send(self, fid, message, now):
        self.kernel.schedule(now, DELIVER, [message.dest], MessageReceived(now, message))


def _kernel(cores: list[Noting]) -> Kernel:
    kernel = Kernel(len(cores), VirtualClock(), camera=None)
    kernel.transport = ToTheDestination(kernel)
    for fid, core in enumerate(cores):
        kernel.add_core(fid, core, 0.0)
    return kernel


def test_one_process_handles_one_entry_at_a_time_and_what_falls_due_meanwhile_waits_in_due_order():
    cores = [Noting(), Noting()]
    load = HostLoad(1.0, None)  # every event costs a second
    load.run(_kernel(cores), 10.0)
    # FLS 0 starts at 0 (busy until 1); FLS 1's start waits until then. FLS 0's timer (due 0.5) waits behind it.
    assert cores[0].seen == [("Started", 0.0), ("TimerFired", 2.0)]
    assert cores[1].seen == [("Started", 1.0), ("TimerFired", 3.0)]
    assert load.lateness_s == [0.0, 1.0, 1.5, 1.5]


def test_two_processes_do_not_wait_for_each_other():
    cores = [Noting(), Noting()]
    load = HostLoad(1.0, [0, 1])
    load.run(_kernel(cores), 10.0)
    assert cores[0].seen == cores[1].seen == [("Started", 0.0), ("TimerFired", 1.0)]  # its start kept it busy to 1


def test_a_processs_own_message_is_handed_over_at_once_and_costs_it_time():
    cores = [Noting(tell=1), Noting()]
    load = HostLoad(1.0, None)
    load.run(_kernel(cores), 10.0)
    # FLS 1 hears FLS 0 at once (at 0, before its own start, which waits), and the delivery kept the process busy
    # for another second: FLS 1 starts at 2.
    assert cores[1].seen[:2] == [("MessageReceived", 0.0), ("Started", 2.0)]
    # Across processes the message waits for the receiver's turn like anything else.
    cores = [Noting(tell=1), Noting()]
    HostLoad(1.0, [0, 1]).run(_kernel(cores), 10.0)
    assert cores[1].seen[:2] == [("Started", 0.0), ("MessageReceived", 1.0)]


def _show(cost: float, hosts: int = 1) -> Simulation:
    sim = Simulation(two_swarm_plan(8), CoreConfig(), WorldConfig(),
                     SimConfig(duration_s=8.0, seed=3, hosts=hosts, host_cost_s=cost), None)
    sim.run()
    return sim


def test_a_loaded_show_is_deterministic_and_later_the_dearer_its_events():
    cheap, dear = _show(1e-5, hosts=2), _show(2e-4, hosts=2)
    again = _show(2e-4, hosts=2)
    assert np.array_equal(dear.positions, again.positions) and dear.load.lateness_s == again.load.lateness_s
    assert np.mean(dear.load.lateness_s) > np.mean(cheap.load.lateness_s) > 0.0
    # Inside one process (whole swarms each) a swarm-mate's pose arrives at once, however loaded the process is:
    # every pose's delay stays 0, as on a networked agent.
    assert all(core.latency.latest_s() == 0.0 for core in dear.cores)


def test_the_cli_reports_the_lateness_and_refuses_a_negative_cost(tmp_path, capsys):
    from planner.plan_file import save_plan

    plan = tmp_path / "p.npz"
    save_plan(two_swarm_plan(6), plan)
    assert main(["simulate", str(plan), "-o", str(tmp_path / "a.mcap"), "--quiet", "--duration", "3",
                 "--host-cost", "1e-4"]) == 0
    late = json.loads(capsys.readouterr().out)["timer_lateness_ms"]
    assert late["p50"] <= late["p99"] <= late["max"] and late["max"] > 0.0
    assert main(["simulate", str(plan), "-o", str(tmp_path / "b.mcap"), "--host-cost", "-1"]) == 2
    assert "host cost -1.0" in capsys.readouterr().err
    assert not (tmp_path / "b.mcap").exists()


def test_failed_flss_cannot_come_back_into_a_loaded_run():
    with pytest.raises(ValueError, match="cannot come back"):
        SimConfig(host_cost_s=1e-5, returns=((1.0, (3,)),))
