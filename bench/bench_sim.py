"""Throughput of the Pioneer I simulator: ``python bench/bench_sim.py [--quick]``.

Measures robot-steps per second (one robot advanced by one control cycle) of

* :class:`PioneerSim` at 1e2, 1e4 and 1e5 lanes (``step`` only, and ``step`` + ``observe``),
  and at 1e4 lanes with the draws before issue 15 (numpy's ``standard_normal`` instead of
  :class:`rpllearn.sim.noise.NormalDraws`), the before/after ratio of one run,
  and at 1e4 lanes with a ball per lane (kicks commanded, balls pushed and bouncing),
* the plain per-robot Python loop (:class:`PioneerReference` over 200 robots),
* ``gymnasium.vector.SyncVectorEnv`` over 16 :class:`PioneerEnv`, and
* :class:`PioneerVectorEnv` at 1e4 lanes,

and prints absolute figures with ratios against the plain loop measured in the same run.
A timing is never a test assertion; this is a report.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections.abc import Callable

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from rpllearn.sim import BallParams, PioneerParams, PioneerReference, PioneerSim
from rpllearn.sim.noise import NormalDraws


def _measure(step: Callable[[], None], robots: int, budget: float) -> tuple[int, float]:
    """Run ``step`` repeatedly for about ``budget`` seconds; return (steps, seconds)."""
    step()  # warm-up
    calib, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < budget * 0.1:
        step()
        calib += 1
    per_step = (time.perf_counter() - t0) / calib
    steps = max(3, int(budget / per_step))
    t0 = time.perf_counter()
    for _ in range(steps):
        step()
    return steps, time.perf_counter() - t0


class _ZigguratDraws:
    """The draws before issue 15: numpy's ``standard_normal`` (a ziggurat) times the
    deviations of the draws it replaces (as the simulator multiplied them then), for the ratio."""

    def __init__(self, draws: NormalDraws, shape: tuple[int, int]) -> None:
        self._scale = np.array(draws._scale).reshape(shape)

    def fill(self, rng: np.random.Generator, out: np.ndarray) -> None:
        rng.standard_normal(out=out)
        np.multiply(out, self._scale, out=out)


def _sim_case(n: int, observe: bool, ziggurat: bool = False) -> tuple[Callable[[], None], int]:
    rng = np.random.default_rng(0)
    sim = PioneerSim(n, PioneerParams(), rng)
    if ziggurat:
        # The simulator's private noise sources swapped for the old draws (bench only).
        wheels, robot = sim._normal_wheels, sim._normal_robot
        sim._normal_wheels = _ZigguratDraws(wheels, (2, n))  # type: ignore[assignment]
        sim._normal_robot = _ZigguratDraws(robot, (5, n))  # type: ignore[assignment]
    cmd_rng = np.random.default_rng(1)
    sim.reset(np.ones(n, bool), *cmd_rng.uniform(-3, 3, (3, n)))
    ct = cmd_rng.uniform(-1.2, 1.2, n)
    cr = cmd_rng.uniform(-7.0, 7.0, n)

    def step() -> None:
        sim.step(ct, cr)
        if observe:
            sim.observe()

    return step, n


def _ball_case(n: int, observe: bool) -> tuple[Callable[[], None], int]:
    # Each ball starts 0.5 m in front of its robot; random kicks (0 to 3 m/s) every cycle, so
    # that kicks, pushes and bounces all happen somewhere among the lanes.
    rng = np.random.default_rng(0)
    sim = PioneerSim(n, PioneerParams(ball=BallParams()), rng)
    cmd_rng = np.random.default_rng(1)
    x, y, theta = cmd_rng.uniform(-3, 3, (3, n))
    sim.reset(
        np.ones(n, bool),
        x,
        y,
        theta,
        ball_x=x + 0.5 * np.cos(theta),
        ball_y=y + 0.5 * np.sin(theta),
    )
    ct = cmd_rng.uniform(-1.2, 1.2, n)
    cr = cmd_rng.uniform(-7.0, 7.0, n)
    kick = cmd_rng.uniform(0.0, 3.0, n)

    def step() -> None:
        sim.step(ct, cr, kick)
        if observe:
            sim.observe()

    return step, n


def _plain_case(n: int) -> tuple[Callable[[], None], int]:
    rng = np.random.default_rng(0)
    robots = [PioneerReference(PioneerParams(), rng) for _ in range(n)]
    cmd_rng = np.random.default_rng(1)
    for r in robots:
        r.reset(*cmd_rng.uniform(-3, 3, 3))
    cmds = [(float(a), float(b)) for a, b in cmd_rng.uniform(-1.2, 1.2, (n, 2)) * [1, 6]]

    def step() -> None:
        for r, (a, b) in zip(robots, cmds, strict=True):
            r.step(a, b)

    return step, n


def _sync_vector_case(n: int) -> tuple[Callable[[], None], int]:
    import gymnasium

    from rpllearn.sim.gym import PioneerEnv

    envs = gymnasium.vector.SyncVectorEnv([lambda: PioneerEnv() for _ in range(n)])
    envs.reset(seed=0)
    actions = np.tile([0.3, 0.5], (n, 1))

    def step() -> None:
        envs.step(actions)

    return step, n


def _vector_env_case(n: int) -> tuple[Callable[[], None], int]:
    from rpllearn.sim.gym import PioneerVectorEnv

    env = PioneerVectorEnv(n)
    env.reset(seed=0)
    actions = np.tile([0.3, 0.5], (n, 1))

    def step() -> None:
        env.step(actions)

    return step, n


def main() -> None:
    """Run the benchmark and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="about 0.2 s per case")
    args = parser.parse_args()
    budget = 0.2 if args.quick else 1.5

    cases: list[tuple[str, Callable[[], tuple[Callable[[], None], int]]]] = [
        ("plain Python loop (PioneerReference)", lambda: _plain_case(200)),
        ("PioneerSim.step", lambda: _sim_case(100, False)),
        ("PioneerSim.step", lambda: _sim_case(10_000, False)),
        ("PioneerSim.step", lambda: _sim_case(100_000, False)),
        ("PioneerSim.step + observe", lambda: _sim_case(10_000, True)),
        ("PioneerSim.step + observe", lambda: _sim_case(100_000, True)),
        ("PioneerSim.step, ziggurat draws", lambda: _sim_case(10_000, False, True)),
        ("PioneerSim.step + observe, ziggurat draws", lambda: _sim_case(10_000, True, True)),
        ("PioneerSim.step with a ball", lambda: _ball_case(10_000, False)),
        ("PioneerSim.step + observe with a ball", lambda: _ball_case(10_000, True)),
        ("SyncVectorEnv(PioneerEnv)", lambda: _sync_vector_case(16)),
        ("PioneerVectorEnv", lambda: _vector_env_case(10_000)),
    ]
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    print(f"budget {budget} s per case, float64, one process\n")
    header = (
        f"{'case':42} {'robots':>8} {'steps':>8} {'seconds':>8} "
        f"{'robot-steps/s':>14} {'x plain':>9}"
    )
    print(header)
    print("-" * len(header))
    plain_rate = None
    for name, make in cases:
        step, robots = make()
        steps, secs = _measure(step, robots, budget)
        rate = robots * steps / secs
        if plain_rate is None:
            plain_rate = rate
        print(
            f"{name:42} {robots:>8} {steps:>8} {secs:>8.3f} {rate:>14.3e} {rate / plain_rate:>9.3g}"
        )


if __name__ == "__main__":
    main()
