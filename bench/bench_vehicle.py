"""Vehicle cost: offline against four quarter-car steps (goal <= 1.5x), lockstep against the quarter-car loop.

The lockstep vehicle loop over ROS against the quarter-car loop at the same rate: goal >= 0.8 of its steps per second.

    .venv/bin/python bench/bench_vehicle.py [--seconds 10] [--rounds 7] [--loop-rounds 5] [--pairs passive:passive]

The vehicle_sedan on a coherent ISO 8608 class D two-track road at 60 km/h, and the
sedan_mr quarter car (its corner) on the class D road of the same seed, 1 kHz control
period, 10 RK4 substeps, a constant command. Two levels, each interleaved round by round
(vehicle, quarter car, ...) so the machine's load hits both alike, median and spread over
the rounds and the ratio of the best rounds:

* core: the compiled step kernels alone (kernel.vehicle_step against kernel.step), on the
  road block the simulations hold, no Python per step beyond the call;
* offline: the stepping objects' advance() (VehicleSimulation with four currents against
  Simulation with one), the path of an offline run and of a lockstep loop.

The ratio is vehicle / (4 x quarter car): one vehicle step against four corner steps.

* lockstep: simulator and controller node in one process on one EventsExecutor, 1 kHz:
  the vehicle loop (VehicleSimulatorNode on the braking_over_bumps scenario, 5 s, and a
  VehicleControllerNode) against the quarter-car loop (SimulatorNode on mr_test1_bump for
  the same 5 s, a ControllerNode), interleaved run by run. Steps per wall second from each
  simulator's FINISHED status; ratio vehicle / quarter car (goal >= 0.8), per pair of laws
  (``--pairs quarter:vehicle``; passive:passive is the loop's own cost, the messages and
  the nodes, with a law that reads nothing).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # run from a checkout
# A private ROS graph, as bench_loop.py: foreign nodes must not answer our states (domains 101-200).
os.environ["ROS_DOMAIN_ID"] = str(101 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

from suspension_sim.plant import kernel  # noqa: E402
from suspension_sim.road.speed import SpeedProfile  # noqa: E402
from suspension_sim.scenario import Scenario  # noqa: E402
from suspension_sim.simulation import Simulation  # noqa: E402
from suspension_sim.vehicle import VehicleRun, VehicleSimulation, load_vehicle_preset, make_two_track_road  # noqa: E402

SPEED_MPS = 60 / 3.6
ISO_D = {"type": "iso8608", "iso_class": "D"}


def _vehicle(seconds: float) -> VehicleSimulation:
    v = load_vehicle_preset("vehicle_sedan")
    road = make_two_track_road({"tracks": "iso8608_coherent", "road": ISO_D}, v.body["wheelbase_m"],
                               v.body["track_front_m"], SPEED_MPS, seed=1)
    return VehicleSimulation(v, VehicleRun(road, SpeedProfile([0.0], [SPEED_MPS]), duration_s=seconds))


def _quarter(seconds: float) -> Simulation:
    road = {f"road.{k}": val for k, val in ISO_D.items()}
    return Simulation(Scenario.from_params({"name": "bench", "plant": "sedan_mr", "speed_mps": SPEED_MPS,
                                            "duration_s": seconds, "seed": 1, **road}))


def _core_steps(sim, n: int) -> float:
    """Seconds per step of the bare kernel over the first block's periods (repeated to n steps)."""
    is_vehicle = isinstance(sim, VehicleSimulation)
    sim.reset()
    m = sim.ROAD_BLOCK_STEPS - 1
    y, out = sim._y.copy(), sim._out.copy()
    if is_vehicle:
        cmd = np.full(4, 1.0)
        args = (sim._rows, sim._stamps)
        t0 = time.perf_counter()
        for k in range(n):
            kernel.vehicle_step(y, cmd, *args, k % m, sim._pv, sim._pc, sim._n_sub, sim._h, sim._work, sim._forces,
                                out)
    else:
        t0 = time.perf_counter()
        for k in range(n):
            kernel.step(y, 1.0, sim._rows, sim._stamps, k % m, sim._p, sim._table_e, sim._table_t, sim._n_sub,
                        sim._h, out)
    return (time.perf_counter() - t0) / n


def _offline_steps(sim, n: int) -> float:
    """Seconds per advance() of the stepping object, n steps from rest."""
    sim.reset()
    command = np.full(4, 1.0) if isinstance(sim, VehicleSimulation) else 1.0
    advance = sim.advance
    t0 = time.perf_counter()
    for _ in range(n):
        advance(command)
    return (time.perf_counter() - t0) / n


LOOP_SECONDS = 5.0          # braking_over_bumps' duration
LOOP_TIMEOUT_S = 300.0


def _loop_rate(vehicle: bool, strategy: str) -> float:
    """Steps per wall second of one lockstep run (simulator + controller node, one executor)."""
    import rclpy
    from rclpy.parameter import Parameter
    from suspension_msgs.msg import SimStatus

    from suspension_common.ros.spin import make_executor

    if vehicle:
        from suspension_ctrl.nodes.vehicle_controller_node import VehicleControllerNode as Controller
        from suspension_sim.nodes.vehicle_simulator_node import VehicleSimulatorNode as Simulator
        scenario = [Parameter("scenario", value="braking_over_bumps")]
    else:
        from suspension_ctrl.nodes.controller_node import ControllerNode as Controller
        from suspension_sim.nodes.simulator_node import SimulatorNode as Simulator
        scenario = [Parameter("duration_s", value=LOOP_SECONDS)]
    sim = Simulator(parameter_overrides=scenario + [Parameter("wait_for_subscribers", value=1)])
    controller = Controller(strategy)
    executor = make_executor()
    for node in (sim, controller):
        executor.add_node(node)
    deadline = time.monotonic() + LOOP_TIMEOUT_S
    while sim.run_state != SimStatus.STATE_FINISHED and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    status = sim.status
    for node in (sim, controller):
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()
    if sim.run_state != SimStatus.STATE_FINISHED or status.commands_accepted != status.step:
        raise SystemExit(f"the {'vehicle' if vehicle else 'quarter-car'} loop did not finish cleanly: "
                         f"{status.step} steps, {status.commands_accepted} commands accepted")
    rclpy.logging.get_logger("bench").info(f"{'vehicle' if vehicle else 'quarter car'} {strategy}: "
                                           f"{status.step * status.real_time_factor / status.t_s:.0f} steps/s")
    return status.step * status.real_time_factor / status.t_s


def _lockstep(pairs: list[tuple[str, str]], rounds: int) -> None:
    import rclpy

    rclpy.init()
    try:
        for quarter_law, vehicle_law in pairs:
            _loop_rate(False, quarter_law), _loop_rate(True, vehicle_law)     # warm-up: compiles, discovery
            q_rates, v_rates = [], []
            for _ in range(rounds):
                q_rates.append(_loop_rate(False, quarter_law))
                v_rates.append(_loop_rate(True, vehicle_law))
            ratios = [v / q for v, q in zip(v_rates, q_rates)]
            print(f"lockstep {quarter_law}:{vehicle_law} vehicle {statistics.median(v_rates):7.0f} steps/s "
                  f"({min(v_rates):.0f}-{max(v_rates):.0f}), quarter car {statistics.median(q_rates):7.0f} steps/s "
                  f"({min(q_rates):.0f}-{max(q_rates):.0f}); vehicle / quarter car: median "
                  f"{statistics.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f}), best runs "
                  f"{max(v_rates) / max(q_rates):.2f} (goal >= 0.8)")
    finally:
        rclpy.try_shutdown()


def _report(name: str, vehicle: list[float], quarter: list[float]) -> None:
    ratios = [v / (4.0 * q) for v, q in zip(vehicle, quarter)]
    print(f"{name:8s} vehicle {statistics.median(vehicle) * 1e6:7.2f} us/step "
          f"({min(vehicle) * 1e6:.2f}-{max(vehicle) * 1e6:.2f}), quarter car {statistics.median(quarter) * 1e6:6.2f} "
          f"us/step ({min(quarter) * 1e6:.2f}-{max(quarter) * 1e6:.2f}); vehicle / 4 quarter: median "
          f"{statistics.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f}), best rounds "
          f"{min(vehicle) / (4.0 * min(quarter)):.2f} (goal <= 1.5)")


def main() -> int:
    """Measure both levels and print the ratios."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per measurement")
    ap.add_argument("--rounds", type=int, default=7, help="interleaved rounds")
    ap.add_argument("--loop-rounds", type=int, default=5, help="interleaved lockstep runs per pair (0: none)")
    ap.add_argument("--pairs", default="passive:passive,continuous_skyhook:modal_skyhook",
                    help="lockstep law pairs quarter_car_strategy:vehicle_strategy, comma-separated")
    args = ap.parse_args()
    n = int(args.seconds * 1000)
    vehicle, quarter = _vehicle(args.seconds), _quarter(args.seconds)
    for sim in (vehicle, quarter):      # compile / load from numba's cache, outside the clock
        _core_steps(sim, 10)
        _offline_steps(sim, 10)
    for name, fn in (("core", _core_steps), ("offline", _offline_steps)):
        v_times, q_times = [], []
        for _ in range(args.rounds):
            v_times.append(fn(vehicle, n))
            q_times.append(fn(quarter, n))
        _report(name, v_times, q_times)
    if args.loop_rounds > 0:
        _lockstep([tuple(p.split(":", 1)) for p in args.pairs.split(",")], args.loop_rounds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
