"""Paper mode with the distance-dependent camera model on the reference chess plan (408 FLSs, G = 50): with the
paper's rules the swarm never goes quiet (about 8 moves per FLS per second after 15 s, docs/REPRODUCTION.md section 4);
with `CoreConfig.noisy_sensor` (frames averaged, noise tolerated) it does. It does not yet reach the HD the sensor's
error implies: FLSs that see none of their swarm-mates keep their deployment error (section 4)."""

from sim_helpers import reference_plan

from agent.config import CoreConfig, WorldConfig
from orchestrator.simulate import SimConfig, Simulation

CHESS = ("chess_408_50_spanning_2", 0.034, 0.0612, 0.0782)


def test_noisy_sensor_rules_make_the_chess_swarm_go_mostly_quiet_with_the_model_sensor():
    plan = reference_plan(*CHESS)
    sim = Simulation(plan, CoreConfig.noisy_sensor("isr"), WorldConfig(sensor="model"),
                     SimConfig(duration_s=14.0, seed=0), None)
    moves_at = {}
    sim.run(lambda t: moves_at.__setitem__(round(t), sim.moves))
    assert moves_at[14] - moves_at[10] < 1.0 * plan.fls_count * 4  # < 1 move per FLS per second at the end
