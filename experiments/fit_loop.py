"""Does a routine learned on fitted dynamics do better than one learned on hand-written guesses?

The "real" robot is PioneerSim with parameters TRUE, unlike specs/agilo/robot.yaml (slower,
later, noisier). Its logs (random commands, `--episodes` x `--steps` cycles) are fitted with
`rpllearn.fit`; then variant_2 of specs/agilo is collected and learned three times, in the
simulator of (a) the hand-written robot.yaml, (b) the fitted one and (c) TRUE itself (the
best one can hope for), and every routine is evaluated on the "real" robot: the declared
test tasks of navigate_with_orientation (`--tasks` tasks, seed `--seed`), simulated with
TRUE, the same tasks and the same noise for all three. Prints each routine's figures and the
paired differences.

    python experiments/fit_loop.py --tasks 200 --seed 1
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.evaluate.run import EvalChoices, TaskResult, run_evaluation
from rpllearn.evaluate.stats import paired_difference
from rpllearn.fit import fit_robot, synth
from rpllearn.fit.report import write_fit
from rpllearn.learn.problem import learn_problem
from rpllearn.runtime.binding import pioneer_params
from rpllearn.runtime.executor import collect
from rpllearn.sim import PioneerParams
from rpllearn.spec import models as m

AGILO = Path(__file__).resolve().parents[1] / "specs" / "agilo"
TASK = "navigate_with_orientation"
PROBLEM = "variant_2"
METRICS = ("time", "position_error", "angle_deviation")

#: The "real" robot: specs/agilo's Pioneer, but slower, later and noisier.
TRUE = {
    "max_trans_accel": 0.9,  # m/s^2 (robot.yaml: 1.5)
    "max_rot_accel": 3.5,  # rad/s^2 (6)
    "max_wheel_speed": 1.0,  # m/s (1.2)
    "latency_cycles": 3,  # (1)
    "actuation_noise": 0.04,  # (0.02)
    "perception_noise_xy": 0.01,  # m (0.005)
    "perception_noise_theta": math.radians(0.3),  # (0.1 deg)
    "perception_noise_v": 0.01,  # m/s (0.005)
    "perception_noise_omega": math.radians(1.0),  # (0.3 deg/s)
}


def _true_robot_yaml(p: PioneerParams) -> str:
    """TRUE as a Robot document in specs/agilo's units."""
    return (
        "kind: Robot\nname: pioneer1\n"
        f"control_cycle: {p.control_cycle} s\nwheel_base: {p.wheel_base} m\n"
        f"max_wheel_speed: {p.max_wheel_speed} m/s\n"
        f"max_trans_accel: {p.max_trans_accel} m/s**2\nmax_rot_accel: {p.max_rot_accel} rad/s**2\n"
        f"command_latency: {p.latency_cycles * p.control_cycle:.6g} s\n"
        f"actuation_noise: {p.actuation_noise}\nperception_noise_xy: {p.perception_noise_xy} m\n"
        f"perception_noise_theta: {math.degrees(p.perception_noise_theta):.6g} deg\n"
        f"perception_noise_v: {p.perception_noise_v} m/s\n"
        f"perception_noise_omega: {math.degrees(p.perception_noise_omega):.6g} deg/s\n"
    )


def _spec_with_robot(root: Path, name: str, robot_yaml: str | None) -> Path:
    """A copy of specs/agilo whose Robot document is `robot_yaml` (None: as it is)."""
    spec = root / name / "agilo"
    shutil.copytree(AGILO, spec)
    if robot_yaml is not None:
        world = (spec / "robot.yaml").read_text(encoding="utf-8").split("---", 1)[1]
        (spec / "robot.yaml").write_text(robot_yaml + "---" + world, encoding="utf-8")
    return spec


def _learn_and_evaluate(
    spec: Path, real: Compiled, n_tasks: int, seed: int
) -> tuple[TaskResult, float]:
    """Collect and learn variant_2 in the spec's simulator; evaluate it on the real robot."""
    with contextlib.chdir(spec.parent):
        compiled = ensure_compiled([spec])
        db = spec.parent / "experiences.duckdb"
        for dist in ("medium_curves", "medium_curves_fast"):
            collect(compiled, db, "nav_experience", dist)
        routine = learn_problem(compiled, db, PROBLEM, spec.parent / "models")
        # The routine as learned (its spec, its compiled plan), run on the real robot.
        on_real = dataclasses.replace(
            compiled, ir=dataclasses.replace(compiled.ir, robot=real.ir.robot)
        )
        choices = EvalChoices(
            problems=[PROBLEM],
            n_tasks=n_tasks,
            seed=seed,
            models_dir=spec.parent / "models",
            baseline=False,
        )
        result = run_evaluation(on_real, TASK, choices, record=0)
    return result, float(routine.metadata["train_mse"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", type=int, default=200, help="test tasks")
    ap.add_argument("--seed", type=int, default=1, help="seed of the test tasks")
    ap.add_argument("--episodes", type=int, default=40, help="logged episodes of the real robot")
    ap.add_argument("--steps", type=int, default=300, help="cycles per logged episode")
    args = ap.parse_args()
    root = Path(tempfile.mkdtemp(prefix="fit_loop_"))
    try:
        hand = _spec_with_robot(root, "hand", None)
        base = pioneer_params(ensure_compiled([hand], root / "build_hand").ir)
        true_params = dataclasses.replace(base, **TRUE)
        real = _spec_with_robot(root, "true", _true_robot_yaml(true_params))
        real_compiled = ensure_compiled([real], root / "build_true")

        # The real robot's logs, and the fit.
        rng = np.random.default_rng(0)
        c_v, c_w = synth.random_commands(rng, args.steps, args.episodes, 1.2, 7.0)
        trace = synth.simulate_pioneer(true_params, c_v, c_w, rng)
        ir = real_compiled.ir
        log = synth.write_log(root / "real_robot.jsonl", ir, synth.experiences(ir, trace))
        fitted = fit_robot(ir, [log])
        doc = real_compiled.spec.one(m.Robot)
        out = root / "fitted_robot.yaml"
        write_fit(fitted, doc.model if doc else None, true_params, out)
        print("fitted from the real robot's logs (true value in brackets):")
        for name, p in fitted.parameters.items():
            print(f"  {name:24} {p.value:.4g} ± {p.se:.2g}  [{getattr(true_params, name):.4g}]")
        fit_spec = _spec_with_robot(root, "fitted", out.read_text(encoding="utf-8"))

        results: dict[str, TaskResult] = {}
        for label, spec in (("hand-written", hand), ("fitted", fit_spec), ("true", real)):
            results[label], mse = _learn_and_evaluate(spec, real_compiled, args.tasks, args.seed)
            print(f"learned {PROBLEM} in the {label} simulator (train mse {mse:.4f})")
        _print(results, args.tasks, args.seed)
    finally:
        shutil.rmtree(root, ignore_errors=True)


def _print(results: dict[str, TaskResult], n_tasks: int, seed: int) -> None:
    print(f"\n{PROBLEM} on the real robot ({n_tasks} test tasks of {TASK}, seed {seed}):")
    print(
        "| learned with | success (95% CI) | time [s] mean / median | position error [m] "
        "mean / median | angle deviation [deg] mean / median |"
    )
    print("|---|---|---|---|---|")
    for label, r in results.items():
        s = r.summaries()[PROBLEM]
        cells = [f"{s['success_rate']:.3f} ({s['success_ci_lo']:.3f}-{s['success_ci_hi']:.3f})"]
        for metric in METRICS:
            cells.append(f"{s[f'{metric}_mean']:.3g} / {s[f'{metric}_median']:.3g}")
        print(f"| {label} | " + " | ".join(cells) + " |")
    print("\npaired on the same tasks and noise (a - b, mean [95% interval]):")
    pairs = (("hand-written", "fitted"), ("fitted", "true"), ("hand-written", "true"))
    for a, b in pairs:
        ea, eb = results[a].episodes[PROBLEM], results[b].episodes[PROBLEM]
        d = paired_difference(ea.succeeded.astype(np.float64), eb.succeeded.astype(np.float64))
        parts = [f"success {d.mean:+.3f} [{d.lo:+.3f}, {d.hi:+.3f}]"]
        for metric in METRICS:
            va = results[a].scores[PROBLEM].values[metric]
            vb = results[b].scores[PROBLEM].values[metric]
            d = paired_difference(va, vb)
            parts.append(f"{metric} {d.mean:+.3g} [{d.lo:+.3g}, {d.hi:+.3g}]")
        print(f"  {a} - {b}: " + "; ".join(parts))


if __name__ == "__main__":
    main()
