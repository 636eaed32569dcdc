"""Learn a learning problem: select experiences, train the learning element, export.

The result is a model artifact (weights and metadata, loaded without unpickling) and a
generated routine module that needs only numpy, with the abstraction's reflection
applied: a control program calls `command(inputs)` with abstract inputs and gets the
command; the runtime calls `predict` between the generated `routine_inputs_*` and
`routine_outputs_*` of the abstraction.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn import __version__
from rpllearn.compiler.codegen import python_header
from rpllearn.compiler.ir import AbstractionIR, ProjectIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.store import EpisodeStore
from rpllearn.errors import TrainError
from rpllearn.learn import TrainedNet
from rpllearn.learn.artifact import load_artifact, save_artifact
from rpllearn.learn.export import Reflection, render_routine_module
from rpllearn.learn.select import selection_sql
from rpllearn.spec.expr import emit_numpy, names_used, parse_expr
from rpllearn.spec.units import parse_unit

__all__ = [
    "LearnedRoutine",
    "default_models_dir",
    "learn_problem",
    "load_routine",
    "select_training_set",
]


@dataclass(frozen=True)
class LearnedRoutine:
    """A learned routine on disk and what it was learned from.

    `source` is the routine's text as exported from `net` (what `module_path` was checked
    to hold); `module()` runs that text, not the file.
    """

    problem: str
    artifact: Path
    module_path: Path
    net: TrainedNet
    metadata: dict[str, Any]
    source: str = field(repr=False)

    def module(self) -> ModuleType:
        """Run the verified routine source in a fresh module.

        The text is compiled here rather than imported from `module_path`: the import system
        would prefer a matching `__pycache__/*.pyc` next to it, which nothing checked.
        """
        name = f"rpllearn_routine_{self.problem}_{abs(hash(self.module_path)) % 10**8}"
        # dont_inherit: this module's `from __future__` flags must not leak into the routine.
        code = compile(self.source, str(self.module_path), "exec", dont_inherit=True)
        mod = ModuleType(name)
        mod.__file__ = str(self.module_path)
        sys.modules[name] = mod
        try:
            exec(code, mod.__dict__)
        except BaseException:
            if sys.modules.get(name) is mod:
                del sys.modules[name]
            raise
        return mod


def default_models_dir(ir: ProjectIR) -> Path:
    return Path("runs") / ir.name / "models"


def select_training_set(
    compiled: Compiled, db: Path, problem: str
) -> tuple[NDArray[np.float64], NDArray[np.float64], str]:
    """The selected inputs and outputs (declared units) and the query that chose them."""
    ir = compiled.ir
    lp = ir.problem(problem)
    ab = ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
    sql, params = selection_sql(ir, lp)
    with EpisodeStore(db, ir, read_only=True) as store:
        rows = store.arrays(sql, params)
    n = len(rows[ab.inputs[0]]) if rows else 0
    if n == 0:
        raise TrainError(
            f"no experiences selected for learning problem '{problem}' (class "
            f"'{lp.experience_class}', distribution '{lp.distribution}') in {db}; collect them "
            f"first: rpllearn collect <specs> -e {lp.experience_class} -d {lp.distribution}"
        )
    x = np.column_stack([np.asarray(rows[c], np.float64) for c in ab.inputs])
    y = np.column_stack([np.asarray(rows[c], np.float64) for c in ab.outputs])
    return x, y, sql


def _reflection(ab: AbstractionIR) -> Reflection:
    """The abstraction's reflection for its routine: the columns it negates and, if its
    condition reads only inputs, that condition in numpy over them."""
    negate = Reflection(
        negate_inputs=tuple(i for i, n in enumerate(ab.inputs) if n in ab.negate),
        negate_outputs=tuple(i for i, n in enumerate(ab.outputs) if n in ab.negate),
    )
    if ab.reflect_when is None:
        return negate
    expr = parse_expr(ab.reflect_when.source)
    used = names_used(expr)
    if any(n not in ab.inputs for n in used):
        return replace(negate, condition=ab.reflect_when.source)
    env = {e.name: parse_unit(e.unit) for e in ab.elements}
    reads = tuple((n, i, ab.element(n).si_factor) for i, n in enumerate(ab.inputs) if n in used)
    return replace(
        negate,
        condition=ab.reflect_when.source,
        numpy=emit_numpy(expr, env, {n: f"x_{n}" for n in ab.inputs}),
        reads=reads,
    )


def routine_source(ir: ProjectIR, problem: str, net: TrainedNet) -> str:
    """The generated routine module: the net (numpy only) plus the reflection wrapper."""
    lp = ir.problem(problem)
    ab = ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
    return render_routine_module(
        net,
        routine_name=problem,
        input_names=ab.inputs,
        output_names=ab.outputs,
        header=python_header(ir, routine=problem),
        reflection=_reflection(ab),
    )


def learn_problem(
    compiled: Compiled,
    db: Path,
    problem: str,
    out_dir: Path | None = None,
    progress: Callable[[int, float, float], None] | None = None,
) -> LearnedRoutine:
    """Train the learning element of `problem` on its selected experiences and export it."""
    from rpllearn.learn.train import RpropParams, TrainConfig, train

    ir = compiled.ir
    lp = ir.problem(problem)
    le = ir.element(lp.learning_element)
    x, y, sql = select_training_set(compiled, db, problem)
    config = TrainConfig(
        hidden_units=le.hidden_units,
        cycles=le.cycles,
        activation=le.activation,
        learning_function=le.function,
        rprop=RpropParams(
            delta0=le.delta0,
            delta_max=le.delta_max,
            delta_min=le.delta_min,
            eta_minus=le.eta_minus,
            eta_plus=le.eta_plus,
            alpha=le.alpha,
        ),
        learning_rate=le.learning_rate,
        validation_fraction=le.validation_fraction,
        seed=le.seed,
    )
    net = train(x, y, config, progress=progress)
    ab = ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
    train_mse, val_mse = net.history[-1] if net.history else (float("nan"), float("nan"))
    metadata: dict[str, Any] = {
        "problem": problem,
        "rpllearn_version": __version__,
        "spec_sha256": ir.sha256,
        "experience_class": lp.experience_class,
        "abstraction": lp.abstraction,
        "distribution": lp.distribution,
        "learning_element": le.name,
        "inputs": list(ab.inputs),
        "outputs": list(ab.outputs),
        "units": {e.name: e.unit for e in ab.elements},
        "query": sql,
        "n_selected": int(x.shape[0]),
        "train_mse": float(train_mse),
        "val_mse": None if np.isnan(val_mse) else float(val_mse),
        "cycles": le.cycles,
    }
    out = out_dir or default_models_dir(ir)
    out.mkdir(parents=True, exist_ok=True)
    artifact = out / f"{problem}.npz"
    save_artifact(artifact, net, metadata)
    module_path = out / f"routine_{problem}.py"
    source = routine_source(ir, problem, net)
    _write_atomic(module_path, source)
    return LearnedRoutine(problem, artifact, module_path, net, metadata, source)


def load_routine(compiled: Compiled, problem: str, out_dir: Path | None = None) -> LearnedRoutine:
    """Load a learned routine; refuse one learned from other specs or a damaged file."""
    out = out_dir or default_models_dir(compiled.ir)
    artifact = out / f"{problem}.npz"
    if not artifact.exists():
        raise TrainError(
            f"no learned routine for '{problem}' in {out}; run: rpllearn learn --problem {problem}"
        )
    net, metadata = load_artifact(artifact)
    lp = compiled.ir.problem(problem)
    ab = compiled.ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
    if metadata.get("inputs") != list(ab.inputs) or metadata.get("outputs") != list(ab.outputs):
        raise TrainError(
            f"{artifact} was learned for other inputs/outputs; learn '{problem}' again"
        )
    if metadata.get("spec_sha256") != compiled.ir.sha256:
        raise TrainError(f"{artifact} was learned from other specs; learn '{problem}' again")
    module_path = out / f"routine_{problem}.py"
    expected = routine_source(compiled.ir, problem, net)
    if not module_path.exists():
        _write_atomic(module_path, expected)
    elif module_path.read_text(encoding="utf-8") != expected:
        # The artifact is checked by its digest; the routine that runs must be its export.
        raise TrainError(
            f"{module_path} does not match {artifact} (edited, or from another learning run); "
            f"delete it to regenerate it from the artifact, or learn '{problem}' again"
        )
    return LearnedRoutine(problem, artifact, module_path, net, metadata, expected)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_suffix(f".py.tmp{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
