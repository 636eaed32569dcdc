"""How much of the variant_2 / variant_3 difference is the nets' random initialisation?

Collects the agilo experiences once, then learns variant_2 and variant_3 with the learning
element's `seed` set to each of `--seeds` (everything else as in specs/agilo) and evaluates
every pair on the declared test tasks with each of `--eval-seeds` (200 tasks each by
default). Prints, per learning seed and evaluation seed, the mean time of both variants and
the paired difference variant_2 - variant_3 with its 95% interval (positive: variant_3 is
faster).

    python experiments/learning_seeds.py --seeds 0-5 --eval-seeds 1,2,3 --tasks 200
"""

from __future__ import annotations

import argparse
import contextlib
import shutil
import tempfile
from pathlib import Path

import numpy as np

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.evaluate.run import EvalChoices, run_evaluation
from rpllearn.evaluate.stats import paired_difference
from rpllearn.learn.problem import learn_problem
from rpllearn.runtime.executor import collect

AGILO = Path(__file__).resolve().parents[1] / "specs" / "agilo"
PROBLEMS = ("variant_2", "variant_3")


def _range(text: str) -> list[int]:
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(x) for x in text.split(",")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0-5", help="learning seeds, e.g. 0-5 or 0,3")
    ap.add_argument("--eval-seeds", default="1,2,3", help="seeds of the test tasks")
    ap.add_argument("--tasks", type=int, default=200, help="test tasks per evaluation")
    args = ap.parse_args()
    root = Path(tempfile.mkdtemp(prefix="learning_seeds_"))
    db = root / "experiences.duckdb"
    diffs: list[float] = []
    print("learn seed | eval seed | variant_2 time [s] | variant_3 time [s] | v2 - v3 [95% CI]")
    try:
        for i, lseed in enumerate(_range(args.seeds)):
            spec = root / f"seed{lseed}" / "agilo"
            shutil.copytree(AGILO, spec)
            learning = spec / "learning.yaml"
            text = learning.read_text(encoding="utf-8")
            learning.write_text(text.replace("cycles: 50\n", f"cycles: 50\nseed: {lseed}\n", 1))
            with contextlib.chdir(spec.parent):
                compiled = ensure_compiled([spec])
                if i == 0:  # the experiences do not depend on the learning seed
                    for dist in ("medium_curves", "medium_curves_fast"):
                        collect(compiled, db, "nav_experience", dist)
                for p in PROBLEMS:
                    learn_problem(compiled, db, p, spec.parent / "models")
                for eseed in _range(args.eval_seeds):
                    choices = EvalChoices(
                        problems=list(PROBLEMS),
                        n_tasks=args.tasks,
                        seed=eseed,
                        models_dir=spec.parent / "models",
                        baseline=False,
                    )
                    result = run_evaluation(
                        compiled, "navigate_with_orientation", choices, record=0
                    )
                    t2, t3 = (result.scores[p].values["time"] for p in PROBLEMS)
                    d = paired_difference(t2, t3)
                    diffs.append(d.mean)
                    print(
                        f"{lseed:10d} | {eseed:9d} | {t2.mean():18.2f} | {t3.mean():18.2f} | "
                        f"{d.mean:+.2f} [{d.lo:+.2f}, {d.hi:+.2f}]",
                        flush=True,
                    )
        print(f"mean of v2 - v3 over all: {np.mean(diffs):+.2f} s")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
