"""Learn a learning problem: select experiences, train the learning element, export.

The result is a model artifact (weights and metadata, loaded without unpickling) and a
generated routine module that needs only numpy, with the abstraction's reflection
applied: a control program calls `command(inputs)` with abstract inputs and gets the
command; the runtime calls `predict` between the generated `routine_inputs_*` and
`routine_outputs_*` of the abstraction.
"""

from __future__ import annotations

import os
import shlex
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from rpllearn import __version__
from rpllearn.compiler.codegen import python_header
from rpllearn.compiler.depends import collected_from, learned_from
from rpllearn.compiler.ir import AbstractionIR, LearningProblemIR, ProjectIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.store import EpisodeStore, command
from rpllearn.defaults import DEFAULT_DB
from rpllearn.errors import TrainError
from rpllearn.fileio import write_atomic
from rpllearn.learn import TrainedNet
from rpllearn.learn.artifact import load_artifact, save_artifact
from rpllearn.learn.export import Reflection, render_routine_module
from rpllearn.learn.select import selection_sql
from rpllearn.records import same_named
from rpllearn.spec.check.digest import (
    SpecDigests,
    describe_changes,
    differing_documents,
    stored_digests,
)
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
    # With system SNNS: the net as an SNNS network file, and its normaliser.
    snns_files: tuple[Path, Path] | None = None

    @property
    def system(self) -> str:
        """The learning system the artifact records (`torch` for artifacts without one)."""
        return str(self.metadata.get("system", "torch"))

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
        _collected_from_these_specs(compiled, store, db, lp)
        rows = store.arrays(sql, params)
        n = len(rows[ab.inputs[0]]) if rows else 0
        passive = 0
        if n == 0 and not lp.passive:  # say so if passive runs are all there is
            passive = store.query(
                "SELECT count(*) FROM episodes e JOIN runs r USING (run_id) "
                "WHERE r.experience_class = ? AND r.distribution = '-'",
                [lp.experience_class],
            )[0][0]
    if n == 0:
        run = _collect_command(ir, db, lp)
        also = (
            f" ({passive} episodes of the class are stored from passive runs, which are of no "
            "distribution: set `passive: true` in the problem's experiences to learn from "
            "them too)"
            if passive
            else ""
        )
        raise TrainError(
            f"no experiences selected for learning problem '{problem}' (class "
            f"'{lp.experience_class}', distribution '{lp.distribution}') in {db}{also}; collect "
            f"them first: {run}"
        )
    for c in (*ab.inputs, *ab.outputs):
        bad = int((~np.isfinite(np.asarray(rows[c], np.float64))).sum())
        if bad:
            raise TrainError(
                f"element '{c}' of abstraction '{ab.name}' is not finite (nan or infinite) in "
                f"{bad} of the {n} experiences selected for learning problem '{problem}'; keep "
                "them out with a `where:` condition in the problem's selection (a comparison "
                "with nan is false), or define the feature where it is finite"
            )
    x = np.column_stack([np.asarray(rows[c], np.float64) for c in ab.inputs])
    y = np.column_stack([np.asarray(rows[c], np.float64) for c in ab.outputs])
    return x, y, sql


def _collected_from_these_specs(
    compiled: Compiled, store: EpisodeStore, db: Path, lp: LearningProblemIR
) -> None:
    """Refuse to learn from runs of the problem's experience class and distribution that
    were collected from specs whose experiences differ from these (another project's, or
    before a feature, the state or the distribution changed). Runs that recorded no digests
    (older rpllearn versions) cannot tell and are learned from."""
    ir, new = compiled.ir, compiled.spec.digests
    runs = store.query(
        "SELECT run_id, spec_sha256, distribution FROM runs WHERE experience_class = ? AND "
        f"distribution IN ({', '.join('?' for _ in lp.distributions)})",
        [lp.experience_class, *lp.distributions],
    )
    for run_id, sha, distribution in runs:
        if sha == ir.sha256 or new is None:
            continue
        old = stored_digests(store.run_digests(str(run_id)))
        counts = collected_from(ir, lp.experience_class, str(distribution))
        changes = differing_documents(old, new, counts, "run") if old is not None else []
        if changes:
            delete = command(ir, db, ["experiences", "delete"], ["--run", str(run_id)])
            collect = (
                _collect_command(ir, db, lp)
                if distribution != "-"  # a passive run's id names its log's file
                else command(
                    ir,
                    db,
                    ["collect"],
                    ["-e", lp.experience_class, "--passive", str(run_id).split("/")[1]],
                )
            )
            raise TrainError(
                f"run {run_id} in {db} was collected from other specs ({'; '.join(changes)} "
                "since), so its experiences are not those of these specs: learn from this "
                "project's own --db, or, if this is it, delete the run and collect again: "
                f"{delete}, then {collect}"
            )


def _collect_command(ir: ProjectIR, db: Path, lp: LearningProblemIR) -> str:
    """The command that collects the experiences of learning problem `lp` into `db`."""
    return command(ir, db, ["collect"], ["-e", lp.experience_class, "-d", lp.distribution])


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


def routine_source(
    compiled: Compiled,
    problem: str,
    net: TrainedNet,
    learned_from: tuple[str, SpecDigests] | None = None,
) -> str:
    """The generated routine module: the net (numpy only) plus the reflection wrapper.

    Its header names the specs' digest and the spec files relative to the project root, so
    that the routine checked when loading it is the same from any working directory; those
    of `learned_from` (a digest and its specs' digests) when the net was learned from specs
    that differ from these only where the routine does not depend on them.
    """
    ir = compiled.ir
    if learned_from is not None:
        ir = replace(ir, sha256=learned_from[0], files=tuple(learned_from[1].documents))
    elif compiled.spec.digests is not None:
        ir = replace(ir, files=tuple(compiled.spec.digests.documents))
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
    from rpllearn.learn.train import RpropParams, TrainConfig, train, validation_rows

    ir = compiled.ir
    lp = ir.problem(problem)
    le = ir.element(lp.learning_element)
    x, y, sql = select_training_set(compiled, db, problem)
    config = same_named(
        TrainConfig,
        le,
        learning_function=le.function,
        rprop=same_named(RpropParams, le),
    )
    net = train(x, y, config, progress=progress)
    ab = ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
    train_mse, val_mse = net.history[-1] if net.history else (float("nan"), float("nan"))
    held_out = validation_rows(x.shape[0], config)
    # the held-out error of each output in its declared unit, what the scaled mse means
    val_rmse = (
        np.sqrt(np.mean((net.predict(x[held_out]) - y[held_out]) ** 2, axis=0))
        if len(held_out)
        else None
    )
    metadata: dict[str, Any] = {
        "problem": problem,
        "rpllearn_version": __version__,
        "spec_sha256": ir.sha256,
        "experience_class": lp.experience_class,
        "abstraction": lp.abstraction,
        "distribution": lp.distribution,
        "passive": lp.passive,
        "learning_element": le.name,
        "system": le.system,
        "inputs": list(ab.inputs),
        "outputs": list(ab.outputs),
        "units": {e.name: e.unit for e in ab.elements},
        "query": sql,
        "experiences_db": os.path.abspath(db),
        "n_selected": int(x.shape[0]),
        "train_mse": float(train_mse),
        "val_mse": None if np.isnan(val_mse) else float(val_mse),
        "val_rmse": None
        if val_rmse is None
        else {name: float(v) for name, v in zip(ab.outputs, val_rmse, strict=True)},
        "cycles": le.cycles,
    }
    if compiled.spec.digests is not None:  # so that a model of other specs says what differs
        metadata["spec_digests"] = compiled.spec.digests.to_json()
    out = out_dir or default_models_dir(ir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TrainError(f"cannot create the models directory {out}: {_reason(exc)}") from None
    artifact = out / f"{problem}.npz"
    save_artifact(artifact, net, metadata)
    module_path = out / f"routine_{problem}.py"
    source = routine_source(compiled, problem, net)
    _write_routine(module_path, source)
    snns_files = None
    if le.system == "SNNS":
        from rpllearn.learn.snns import NetNames, write_snns

        snns_files = write_snns(
            net,
            out,
            NetNames(problem, ab.inputs, ab.outputs),
            learning_function=le.function,
            by=f"rpllearn {__version__} from specs sha256:{ir.sha256}",
        )
    return LearnedRoutine(problem, artifact, module_path, net, metadata, source, snns_files)


def relearn_command(
    compiled: Compiled, problem: str, out_dir: Path | None = None, db: Path | str | None = None
) -> str:
    """The command that learns `problem` again from these specs, runnable as printed in the
    working directory: the spec paths, and `--models` and `--db` unless they are the
    defaults."""
    digests = compiled.spec.digests
    paths = digests.paths if digests is not None and digests.paths else (compiled.spec.root,)
    args = ["rpllearn", "learn", *paths, "--problem", problem]
    if out_dir is not None and os.path.abspath(out_dir) != os.path.abspath(
        default_models_dir(compiled.ir)
    ):
        args += ["--models", str(out_dir)]
    if db is not None and os.path.abspath(db) != os.path.abspath(DEFAULT_DB):
        args += ["--db", _shown(Path(db))]
    return shlex.join(args)


def _shown(path: Path) -> str:
    """`path` relative to the working directory when it is under it, else absolute."""
    absolute = os.path.abspath(path)
    here = os.getcwd()
    try:
        inside = os.path.commonpath([absolute, here]) == here
    except ValueError:  # another drive
        inside = False
    return os.path.relpath(absolute, here) if inside else absolute


def _learned_from(
    compiled: Compiled, lp: LearningProblemIR, metadata: dict[str, Any]
) -> Literal["these specs", "other specs", "unknown specs"] | tuple[str, SpecDigests]:
    """Whether a model of `lp` (its `metadata`) was learned from these specs: from these
    very specs; from specs that differ only where the model does not depend on them
    (`rpllearn.compiler.depends.learned_from`), given as their digest and digests; from
    other specs; or from specs it does not describe (models of older rpllearn versions)."""
    sha = metadata.get("spec_sha256")
    if sha == compiled.ir.sha256:
        return "these specs"
    old, new = SpecDigests.from_json(metadata.get("spec_digests")), compiled.spec.digests
    if old is None or new is None or not isinstance(sha, str):
        return "unknown specs"

    changed = differing_documents(old, new, learned_from(compiled.ir, lp.name), "meaning")
    return "other specs" if changed else (sha, old)


def _other_specs(
    compiled: Compiled, artifact: Path, problem: str, metadata: dict[str, Any], command: str
) -> TrainError:
    """The refusal of a model learned from other specs: what differs, when the model says
    what it was learned from (models of older rpllearn versions do not)."""
    old = SpecDigests.from_json(metadata.get("spec_digests"))
    new = compiled.spec.digests
    if old is None or new is None:
        return TrainError(f"{artifact} was learned from other specs; learn '{problem}' again")
    changes = describe_changes(old, new)
    what = "; ".join(changes) if changes else "no file or document differs, but their hash does"
    lp = compiled.ir.problem(problem)
    collected = differing_documents(
        old, new, collected_from(compiled.ir, lp.experience_class, lp.distribution), "run"
    )
    if collected:  # learning again would be refused until they are collected again
        return TrainError(
            f"{artifact} was learned from other specs: {what}. Its experiences follow from "
            f"what changed ({'; '.join(collected)}): collect them again first (learn says "
            f"how), then learn it again: {command}"
        )
    return TrainError(f"{artifact} was learned from other specs: {what}. Learn it again: {command}")


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def load_routine(compiled: Compiled, problem: str, out_dir: Path | None = None) -> LearnedRoutine:
    """Load a learned routine; refuse one learned from other specs or a damaged file.

    A model of other specs is refused with what differs between the specs it was learned
    from and these (files added, removed and changed, and the documents changed in each)
    and the command that learns it again.
    """
    out = out_dir or default_models_dir(compiled.ir)
    artifact = out / f"{problem}.npz"
    if not artifact.exists():
        raise TrainError(
            f"no learned routine for '{problem}' in {out}; run: "
            + relearn_command(compiled, problem, out_dir)
        )
    net, metadata = load_artifact(artifact)
    db = metadata.get("experiences_db")  # models of older versions do not say
    command = relearn_command(compiled, problem, out_dir, db if isinstance(db, str) else None)
    lp = compiled.ir.problem(problem)
    ab = compiled.ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
    learned_from = _learned_from(compiled, lp, metadata)
    if learned_from == "other specs":
        raise _other_specs(compiled, artifact, problem, metadata, command)
    if metadata.get("inputs") != list(ab.inputs) or metadata.get("outputs") != list(ab.outputs):
        raise TrainError(
            f"{artifact} was learned for other inputs/outputs; learn '{problem}' again"
        )
    if learned_from == "unknown specs":
        raise _other_specs(compiled, artifact, problem, metadata, command)
    module_path = out / f"routine_{problem}.py"
    expected = routine_source(
        compiled, problem, net, learned_from if isinstance(learned_from, tuple) else None
    )
    try:
        on_disk: str | None = module_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        on_disk = None
    except UnicodeDecodeError:
        on_disk = ""  # not the export, which is UTF-8
    except OSError as exc:
        raise TrainError(
            f"cannot read the routine {module_path}: {_reason(exc)}; remove it to regenerate "
            f"it from {artifact}, or learn it again: {command}"
        ) from None
    if on_disk is None:
        _write_routine(module_path, expected)
    elif on_disk != expected:
        # The artifact is checked by its digest; the routine that runs must be its export.
        raise TrainError(
            f"{module_path} does not match {artifact} (edited, or from another learning run); "
            f"delete it to regenerate it from the artifact, or learn it again: {command}"
        )
    return LearnedRoutine(problem, artifact, module_path, net, metadata, expected)


def _write_routine(path: Path, text: str) -> None:
    try:
        write_atomic(path, text)
    except OSError as exc:
        raise TrainError(f"cannot write the routine {path}: {_reason(exc)}") from None
