"""Robot benchmarks: simulation speed, IK time per solve, insertion against batch learning.

Run:  .venv/bin/python benchmarks/bench_robot.py [--repeats 3]

Prints

* simulated seconds per wall second while executing a learned figurine (target >= 5x real time),
  for the bare physics loop (10 steps of 2 ms per 50 Hz cycle) and for the LAP controller's
  gluing loop (with safety checks and state publishing), and while teaching;
* the median time of one damped least-squares IK solve, warm-started along a path and cold
  from the rest posture, with the worst position error along the path;
* the MSE of insertion and of batch learning on the figurines (first figurine taught whole, the
  second figurine's head re-taught), with their kernel counts and times.
"""

from __future__ import annotations

import argparse
import statistics
import time

from apprentice.messages import TaskParameters
from apprentice.robot.controller import LAPController
from apprentice.robot.evaluation import insertion_vs_batch
from apprentice.robot.figurines import figurine
from apprentice.robot.kinaesthetic import KinaestheticDemonstrations
from apprentice.robot.kinematics import REST_POSTURE, Kinematics
from apprentice.robot.learning import DEFAULT_PHI
from apprentice.robot.simulation import SimulatedIiwa


def bench_ik(repeats: int) -> None:
    kin = Kinematics()
    path = figurine("figurine_two").path_3d()
    start = kin.solve(path[0], REST_POSTURE).q
    warm, errors = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _, err = kin.solve_path(path, start)
        warm.append((time.perf_counter() - t0) / len(path))
        errors.append(err.max())
    cold = []
    for target in path[:: len(path) // 50]:
        t0 = time.perf_counter()
        kin.solve(target, REST_POSTURE)
        cold.append(time.perf_counter() - t0)
    print(
        f"IK per solve, warm-started along a {len(path)}-point path: "
        f"median {statistics.median(warm) * 1e3:.3f} ms; worst position error "
        f"{max(errors) * 1e3:.2f} um (requirement < 100 um)"
    )
    print(
        f"IK per solve, cold from the rest posture: median {statistics.median(cold) * 1e3:.3f} ms"
    )


def bench_simulation(repeats: int) -> None:
    sim = SimulatedIiwa()
    controller = LAPController(sim, publish=lambda state: None)
    source = KinaestheticDemonstrations(controller)
    t0 = time.perf_counter()
    demo = source.record("figurine_one")
    teach_wall = time.perf_counter() - t0
    model = controller.learn(demo)
    params = TaskParameters(
        figurine="figurine_one", part="outline", speed_mm_s=40.0, glue_type="continuous"
    )
    factors, errors = [], []
    for _ in range(repeats):
        result = controller.produce(model, params)
        factors.append(result.realtime_factor)
        errors.append(result.tracking_error_mm.max())
    sim.reset(REST_POSTURE)
    n = 500
    t0 = time.perf_counter()
    for _ in range(n):
        sim.command_joints(REST_POSTURE)
        sim.wait_cycle()
    bare = n * sim.control_period / (time.perf_counter() - t0)
    print(f"physics loop alone: {bare:.1f}x real time (50 Hz cycles of 10 x 2 ms steps)")
    print(
        f"gluing execution (LAP controller, {result.sim_seconds:.1f} s of robot time): "
        f"median {statistics.median(factors):.1f}x real time (target >= 5x); "
        f"tracking error max {max(errors):.3f} mm"
    )
    print(
        f"kinaesthetic teaching ({demo.duration:.1f} s, with the approach move): "
        f"{demo.duration / teach_wall:.1f}x real time"
    )


def bench_insertion() -> None:
    controller = LAPController(SimulatedIiwa())
    source = KinaestheticDemonstrations(controller)
    first = source.record("figurine_one")
    head = source.record("figurine_two/head")
    model = controller.learn(first)
    c = insertion_vs_batch(model, first, head, phi=DEFAULT_PHI)
    s = c.summary()
    print(
        f"insertion vs batch on the figurines (phi = {DEFAULT_PHI} mm^2): "
        f"MSE inserted {s['mse_inserted_mm2']:.4f} mm^2 ({s['kernels_inserted']} kernels, "
        f"{s['relearned_kernels']} re-learned, {s['seconds_inserted'] * 1e3:.0f} ms), "
        f"batch {s['mse_batch_mm2']:.4f} mm^2 ({s['kernels_batch']} kernels, "
        f"{s['seconds_batch'] * 1e3:.0f} ms); ratio inserted/batch "
        f"{s['mse_inserted_mm2'] / s['mse_batch_mm2']:.2f}"
    )
    whole_two = source.record("figurine_two")
    fresh = controller.learn(whole_two)
    print(
        f"for scale: a fresh full demonstration of figurine two learns with "
        f"{fresh.n_kernels_} kernels, MSE {fresh.mse_:.4f} mm^2"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="repetitions of timed runs")
    args = parser.parse_args()
    bench_ik(args.repeats)
    bench_simulation(args.repeats)
    bench_insertion()


if __name__ == "__main__":
    main()
