"""Figures for the robot side of the tick: inverse kinematics and the pybullet stand-in.

Prints per-call times (p50/p99/p999/max, microseconds) of ``forward``, ``inverse_nearest``
(alone and with the ``i``-packet conversion in front), of ``nearest_reachable_values`` (the
loop's: reachable poses, and the same poses pushed 0.5 m beyond the workspace's edge, brought
back), and of one ``RobotSim`` period
(command + step + read), and the tracking error of the simulated servo on a smooth in-limit
trajectory. Figures, not assertions: the machine is shared and noisy.

    .venv/bin/python benchmarks/bench_kinematics.py [--quick] [--seed N]
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import time
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from c5g_client.profile import RobotProfile, load_profile
from c5g_client.sim import RobotSim
from comau_description.kinematics import (
    forward,
    inverse_nearest,
    inverse_nearest_values,
    pose_from_cartesian_values,
    pose_to_cartesian_values,
)
from comau_description.kinematics.reach import nearest_reachable_values

FULL_CALLS = 10_000
QUICK_CALLS = 1_000
PERIOD_S = 0.002
# The teleoperation case: the new target is close to the current joints (one tick of motion at
# most a few degrees), so the seed is perturbed by this much per joint.
SEED_PERTURBATION_RAD = 0.02

FloatArray = npt.NDArray[np.float64]


def _percentiles_us(samples_ns: Sequence[int]) -> str:
    values = np.asarray(samples_ns, dtype=np.float64) / 1e3
    p50, p99, p999 = np.percentile(values, [50, 99, 99.9])
    return f"p50 {p50:7.2f}  p99 {p99:7.2f}  p999 {p999:8.2f}  max {values.max():8.2f} us"


def _time_calls(function: Callable[[int], object], count: int) -> tuple[list[int], float]:
    """Wall-clock time of each call, and the mean thread CPU time per call (us).

    On a shared machine the wall-clock tail is mostly time spent descheduled; the CPU time says
    what the call itself costs.
    """
    samples = [0] * count
    clock = time.perf_counter_ns
    cpu_start = time.thread_time_ns()
    for index in range(count):
        start = clock()
        function(index)
        samples[index] = clock() - start
    cpu_per_call_us = (time.thread_time_ns() - cpu_start) / count / 1e3
    return samples, cpu_per_call_us


def _random_joints(profile: RobotProfile, rng: np.random.Generator, count: int) -> FloatArray:
    return rng.uniform(profile.position_min_rad, profile.position_max_rad, size=(count, 6))


def bench_kinematics(profile: RobotProfile, count: int, rng: np.random.Generator) -> None:
    joints = _random_joints(profile, rng, count)
    poses = [forward(q, profile.geometry) for q in joints]
    currents = np.clip(
        joints + rng.normal(0.0, SEED_PERTURBATION_RAD, joints.shape),
        profile.position_min_rad,
        profile.position_max_rad,
    )
    values = [pose_to_cartesian_values(p, r) for p, r in poses]
    out = np.zeros(6)
    failures = 0

    def nearest(i: int) -> object:
        return inverse_nearest(poses[i][0], poses[i][1], currents[i], profile, out)

    def from_values(i: int) -> object:
        position, rotation = pose_from_cartesian_values(values[i])
        return inverse_nearest(position, rotation, currents[i], profile, out)

    def from_values_scalar(i: int) -> object:
        return inverse_nearest_values(values[i], currents[i], profile, out)

    def from_home(i: int) -> object:
        return inverse_nearest(poses[i][0], poses[i][1], profile.home_rad, profile, out)

    def fk(i: int) -> object:
        return forward(joints[i], profile.geometry)

    def reachable(i: int) -> object:
        return nearest_reachable_values(values[i], currents[i], profile, out)

    far = [v.copy() for v in values]
    for v in far:
        v[:3] += 500.0 * v[:3] / np.linalg.norm(v[:3])  # 0.5 m further out from the base

    def brought_back(i: int) -> object:
        return nearest_reachable_values(far[i], currents[i], profile, out)

    print(f"kinematics, {count} random reachable poses (FK of random in-limit joints)")
    for label, function in (
        ("forward", fk),
        ("inverse_nearest (seed +-0.02)", nearest),
        ("inverse_nearest (seed = home)", from_home),
        ("pose_from_cartesian + nearest", from_values),
        ("inverse_nearest_values", from_values_scalar),
        ("nearest_reachable_values", reachable),
        ("  ... 0.5 m out of reach", brought_back),
    ):
        samples, cpu_us = _time_calls(function, count)
        print(f"  {label:<32}{_percentiles_us(samples)}  cpu mean {cpu_us:6.2f} us")
    for i in range(count):
        result = inverse_nearest(poses[i][0], poses[i][1], currents[i], profile, out)
        if result is None:
            failures += 1
    print(f"  unsolved within limits: {failures} of {count}")


def bench_sim(profile: RobotProfile, count: int) -> None:
    """One period of the stand-in, on a smooth sinusoid that respects speeds and accelerations."""
    home = profile.home_rad.copy()
    amplitude = np.radians([30.0, 30.0, -30.0, 60.0, -30.0, 90.0])
    omega = 2.0 * math.pi * 0.45  # peak speed 0.61, peak acceleration 0.86 of the limits
    commands = np.array(
        [
            home
            + amplitude * math.sin(omega * k * PERIOD_S) * (1.0 - math.exp(-5.0 * k * PERIOD_S))
            for k in range(1, count + 1)
        ]
    )
    measured = np.zeros(6)
    errors = np.zeros(count)
    with RobotSim(profile, PERIOD_S) as sim:

        def period(k: int) -> None:
            sim.command(commands[k])
            sim.step()
            sim.read_positions(measured)

        samples = [0] * count
        clock = time.perf_counter_ns
        cpu_ns = 0
        for k in range(count):
            cpu_start = time.thread_time_ns()
            start = clock()
            period(k)
            samples[k] = clock() - start
            cpu_ns += time.thread_time_ns() - cpu_start
            errors[k] = np.abs(measured - commands[k]).max()
    print(f"RobotSim at {PERIOD_S * 1e3:g} ms, {count} periods of command + step + read_positions")
    cpu_us = cpu_ns / count / 1e3
    print(f"  {'per period':<32}{_percentiles_us(samples)}  cpu mean {cpu_us:6.2f} us")
    print(
        f"  tracking error |meas - cmd|     max {errors.max():.3e} rad  "
        f"p99 {np.percentile(errors, 99):.3e} rad  mean {errors.mean():.3e} rad"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    parser.add_argument(
        "--quick", action="store_true", help=f"{QUICK_CALLS} calls, not {FULL_CALLS}"
    )
    parser.add_argument("--seed", type=int, default=1, help="random seed of the poses")
    args = parser.parse_args(argv)
    count = QUICK_CALLS if args.quick else FULL_CALLS
    profile = load_profile()
    rng = np.random.default_rng(args.seed)
    load_1, load_5, _ = os.getloadavg()
    print(
        f"load average {load_1:.2f} (1 min) {load_5:.2f} (5 min) on {os.cpu_count()} CPUs, GC off"
    )
    gc_was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()  # as inside the control loop
    try:
        bench_kinematics(profile, count, rng)
        bench_sim(profile, count)
    finally:
        if gc_was_enabled:
            gc.enable()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
