"""How often does `rpllearn fit-robot` bracket the true parameters?

For each seed: draw the robot's parameters (`rpllearn.fit.synth.random_params`), drive
PioneerSim with random commands (`--episodes` episodes of `--steps` cycles, with perception
and wheel noise), write the logs as JSON Lines in specs/agilo's units, fit them (with a
`--boot`-resample bootstrap) and count, per parameter, whether the true value lies in the
reported interval. The same for logs of a first-order lag (dynamics the simulator cannot
express): how often the model check flags them, and how often it flags the simulator's own.

    python experiments/fit_coverage.py --seeds 0-199
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from rpllearn.compiler.pipeline import compile_project
from rpllearn.fit import fit_robot, synth
from rpllearn.fit.estimate import PARAMETERS
from rpllearn.runtime.binding import pioneer_params

AGILO = Path(__file__).resolve().parents[1] / "specs" / "agilo"


def _range(text: str) -> list[int]:
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(x) for x in text.split(",")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0-199", help="seeds, e.g. 0-199 or 3,5")
    ap.add_argument("--episodes", type=int, default=20, help="episodes per log")
    ap.add_argument("--steps", type=int, default=200, help="cycles per episode")
    ap.add_argument("--boot", type=int, default=200, help="bootstrap resamples")
    args = ap.parse_args()
    ir = compile_project([AGILO]).ir
    base = pioneer_params(ir)
    seeds = _range(args.seeds)
    inside = {name: 0 for name in PARAMETERS}  # in the reported interval
    within_2se = {name: 0 for name in PARAMETERS}  # within 2 bootstrap standard errors
    flagged = {"pioneer": 0, "lag": 0}
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            rng = np.random.default_rng(seed)
            truth = synth.random_params(rng, base)
            c_v, c_w = synth.random_commands(rng, args.steps, args.episodes, 1.2, 7.0)
            for kind in ("pioneer", "lag"):
                if kind == "pioneer":
                    trace = synth.simulate_pioneer(truth, c_v, c_w, rng)
                else:
                    tau = (float(rng.uniform(0.1, 0.5)), float(rng.uniform(0.05, 0.3)))
                    trace = synth.simulate_lag(truth, c_v, c_w, rng, tau)
                log = synth.write_log(Path(tmp) / f"{kind}.jsonl", ir, synth.experiences(ir, trace))
                result = fit_robot(ir, [log], n_boot=args.boot, seed=seed)
                flagged[kind] += not result.check.fits
                if kind == "pioneer":
                    for name in PARAMETERS:
                        p = result.parameters[name]
                        true = getattr(truth, name)
                        inside[name] += bool(p.low <= true <= p.high)
                        within_2se[name] += bool(abs(p.value - true) <= 2.0 * p.se)
    n = len(seeds)
    print(
        f"{n} seeds, {args.episodes} episodes x {args.steps} cycles, {args.boot} resamples "
        f"({time.perf_counter() - start:.0f} s)"
    )
    print("parameter               | in the reported interval | within 2 s.e.")
    for name in PARAMETERS:
        print(
            f"{name:23} | {inside[name] / n:.3f} ({inside[name]}/{n}) | {within_2se[name] / n:.3f}"
        )
    total, total2 = sum(inside.values()), sum(within_2se.values())
    cases = n * len(PARAMETERS)
    print(f"{'all':23} | {total / cases:.3f} ({total}/{cases}) | {total2 / cases:.3f}")
    print(
        f"model check flags the simulator's own logs: {flagged['pioneer']}/{n}; "
        f"first-order-lag logs: {flagged['lag']}/{n}"
    )


if __name__ == "__main__":
    main()
