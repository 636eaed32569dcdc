"""The agilo experiment with settings changed back one at a time: why specs/agilo says what
it says.

Each setting copies specs/agilo, applies its edits to the YAML text, collects, learns the
three variants and evaluates `navigate_with_orientation` on 200 tasks for each of the seeds
1, 2 and 3. Prints per setting and seed the successes of every routine, the mean times of
variant_2 and variant_3 and their paired difference (positive: variant_3 is faster).

    python experiments/agilo_settings.py            # every setting
    python experiments/agilo_settings.py paper_ranges
"""

from __future__ import annotations

import contextlib
import shutil
import sys
import tempfile
from pathlib import Path

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.evaluate.run import EvalChoices, run_evaluation
from rpllearn.evaluate.stats import paired_difference
from rpllearn.learn.problem import learn_problem
from rpllearn.runtime.executor import collect

AGILO = Path(__file__).resolve().parents[1] / "specs" / "agilo"
D, T = "distributions.yaml", "tasks.yaml"
FINAL_STEPS = """      # A curve passed beside the goal: drive the last decimetres slowly.
      - programmed: pure_pursuit
        parameters: {v_max: 0.3 m/s}
        until: hypot(x - x_goal, y - y_goal) < 0.1 m
"""
SETTINGS: dict[str, list[tuple[str, str, str]]] = {
    "as_specified": [],
    # the paper's distributions (sec. 3.2 and 4)
    "paper_ranges": [
        (D, "theta_end: {constant: 170.0, unit: deg}", "theta_end: {constant: 90.0, unit: deg}"),
        (D, "range: [20.0, 180.0], step: 4.0", "range: [20.0, 60.0], step: 1.0"),
        (D, "range: [20.0, 180.0], step: 4.0", "range: [20.0, 60.0], step: 1.0"),
        (D, "{systematic: {range: [0.2, 1.2]", "{systematic: {range: [0.2, 1.0]"),
        (D, "{systematic: {range: [0.6, 1.2]", "{systematic: {range: [0.6, 1.0]"),
        (D, "translation: {range: [0.0, 1.2]", "translation: {range: [0.0, 1.0]"),
    ],
    "lookahead_0.8m": [(T, "lookahead: 1.2 m", "lookahead: 0.8 m")],
    "no_slow_last_step": [(T, FINAL_STEPS, "")],
}


def run(name: str, edits: list[tuple[str, str, str]]) -> None:
    root = Path(tempfile.mkdtemp(prefix=f"agilo_{name}_"))
    try:
        spec = root / "agilo"
        shutil.copytree(AGILO, spec)
        for fname, old, new in edits:
            path = spec / fname
            text = path.read_text(encoding="utf-8")
            if old not in text:
                raise SystemExit(f"{name}: {old!r} is not in {fname}")
            path.write_text(text.replace(old, new, 1), encoding="utf-8")
        with contextlib.chdir(root):
            compiled = ensure_compiled([spec])
            db = root / "experiences.duckdb"
            for dist in ("medium_curves", "medium_curves_fast"):
                collect(compiled, db, "nav_experience", dist)
            for p in ("variant_1", "variant_2", "variant_3"):
                learn_problem(compiled, db, p, root / "models")
            for seed in (1, 2, 3):
                choices = EvalChoices(n_tasks=200, seed=seed, models_dir=root / "models")
                result = run_evaluation(compiled, "navigate_with_orientation", choices, record=0)
                wins = " ".join(
                    f"{n} {int(ep.succeeded.sum())}" for n, ep in result.episodes.items()
                )
                t2 = result.scores["variant_2"].values["time"]
                t3 = result.scores["variant_3"].values["time"]
                d = paired_difference(t2, t3)
                print(
                    f"{name:18s} seed {seed}: successes of 200: {wins}; time variant_2 "
                    f"{t2.mean():.2f} s, variant_3 {t3.mean():.2f} s, v2 - v3 {d.mean:+.2f} "
                    f"[{d.lo:+.2f}, {d.hi:+.2f}]",
                    flush=True,
                )
    finally:
        shutil.rmtree(root, ignore_errors=True)


def main() -> None:
    names = sys.argv[1:] or list(SETTINGS)
    for name in names:
        if name not in SETTINGS:
            raise SystemExit(f"unknown setting {name!r}; settings: {', '.join(SETTINGS)}")
        run(name, SETTINGS[name])


if __name__ == "__main__":
    main()
