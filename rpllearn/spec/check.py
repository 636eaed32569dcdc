"""Load and check a spec project: schema, names, references, units and expressions.

`load_project` is the whole front end: it reads the YAML documents, validates each with
its pydantic model, then checks every reference across documents and dimension-checks
every expression and quantity. All errors are collected and raised together as one
`SpecError`; a project that loads is consistent, so later stages need not re-check.
"""

from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pint
from pydantic import BaseModel, ValidationError

from rpllearn import catalog
from rpllearn.defaults import MAX_EPISODE_STEPS
from rpllearn.diagnostics import Diagnostic, SourcePos
from rpllearn.errors import ExprError, SpecError
from rpllearn.spec import models as m
from rpllearn.spec.check_log import check_log_distribution
from rpllearn.spec.check_task import BALL_FIELDS, ROBOT_FIELDS, check_control_task
from rpllearn.spec.context import CheckContext, article, did_you_mean
from rpllearn.spec.expr import Binary, BoolOp, Compare, Expr, Name, Num, names_used, parse_expr
from rpllearn.spec.loader import (
    RawDocument,
    discover,
    display_path,
    load_files,
    printable_path,
)
from rpllearn.spec.project import Checked, PathT, Quantity, SpecProject, parse_quantity
from rpllearn.spec.units import dimension_name, format_unit, parse_unit, si_factor, ureg

__all__ = [
    "Checked",
    "Quantity",
    "SpecProject",
    "load_project",
    "parse_quantity",
]

LEARNING_SYSTEMS = ("torch", "SNNS")
ACTIVATIONS = ("logistic", "tanh", "relu")
LEARNING_FUNCTIONS = ("rprop", "adam", "sgd")

_IDENT_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"
#: Above this many values a distribution is a typo (a step far too small), not a plan.
MAX_VALUES = 10_000_000
#: Parameterizations of one distribution (its cross product, joint groups zipped).
MAX_PARAMETERIZATIONS = 10_000_000
#: The largest seed: seeds are stored as BIGINT.
MAX_SEED = 2**63 - 1
_DEFAULT_CONTROL_CYCLE = 0.1  # s, as `Robot.control_cycle`


def load_project(paths: Sequence[Path]) -> SpecProject:
    """Load and check the spec project in `paths`; raise SpecError with every error.

    The project's hash depends only on its contents and its files' paths relative to the
    project root (the directory given, or the common parent of what is given), not on the
    working directory or how the paths were written.
    """
    bad = [name for name in map(printable_path, paths) if name is not None]
    if bad:
        msg = "the path is not valid UTF-8; rename it in UTF-8 (or give a UTF-8 path to it)"
        raise SpecError([Diagnostic("E001", msg, SourcePos(name, 1, 1)) for name in bad])
    files = discover(paths)
    root = ", ".join(display_path(p) for p in paths)
    if not files:
        raise SpecError([Diagnostic("E009", f"no .yaml files in {root}", SourcePos(root, 1, 1))])
    contents: dict[Path, bytes] = {}  # the bytes the loader read: files are read once
    raws, diags = load_files(files, contents)
    base = _project_root(paths)
    digest = hashlib.sha256()
    for f in files:
        digest.update(_file_record(_relative_to(f, base), contents.get(f, b"")))
    documents: list[Checked[Any]] = []
    for raw in raws:
        doc, errs = _validate(raw)
        diags.extend(errs)
        if doc is not None:
            documents.append(doc)
    project = SpecProject(
        root, tuple(display_path(f) for f in files), digest.hexdigest(), documents
    )
    if not diags:
        diags.extend(_Checker(project).run())
    if diags:
        raise SpecError(sorted(diags, key=Diagnostic.sort_key))
    if project.log_files:  # the logs distributions are taken from are part of the specs
        for name, data in project.log_files:
            digest.update(_file_record(_relative_to(Path(name), base), data))
        project.sha256 = digest.hexdigest()
    return project


def _project_root(paths: Sequence[Path]) -> str:
    """The absolute directory the project's files are named relative to in its hash."""
    dirs = [
        os.path.abspath(p) if p.is_dir() else os.path.dirname(os.path.abspath(p)) for p in paths
    ]
    try:
        return os.path.commonpath(dirs)
    except ValueError:  # paths on different drives
        return ""


def _relative_to(path: Path, root: str) -> str:
    absolute = os.path.abspath(path)
    try:
        return Path(os.path.relpath(absolute, root)).as_posix() if root else absolute
    except ValueError:  # another drive than the root's
        return Path(absolute).as_posix()


def _file_record(name: str, data: bytes) -> bytes:
    """What the hash reads of a file: its name and bytes, each length-prefixed (so that no
    two projects give the same sequence of bytes)."""
    encoded = name.encode("utf-8", "surrogateescape")
    return b"".join(len(part).to_bytes(8, "little") + part for part in (encoded, data))


def _validate(raw: RawDocument) -> tuple[Checked[Any] | None, list[Diagnostic]]:
    kind = raw.data.get("kind")
    model = m.DOCUMENT_KINDS.get(str(kind))
    if model is None:
        hint = did_you_mean(str(kind), m.DOCUMENT_KINDS)
        kinds = ", ".join(m.DOCUMENT_KINDS)
        msg = f"unknown kind '{kind}'{hint} (kinds: {kinds})"
        return None, [raw.diag("E008", msg, ("kind",), length=len(str(kind)))]
    try:
        return Checked(raw, model.model_validate(raw.data)), []
    except ValidationError as exc:
        errors = exc.errors()
    # An error inside a union (`int | list[int]`) comes once per branch, its loc naming the
    # branch. If a branch got past the value's shape (its errors lie deeper), report only
    # those; otherwise one error naming the forms the value could take.
    groups: dict[tuple[PathT, bool], list[tuple[Any, PathT, str | None]]] = {}
    for err in errors:
        path, branch, depth = _data_path(raw.data, err["loc"])
        key = (path[:depth], True) if branch is not None else (path, False)
        groups.setdefault(key, []).append((err, path, branch))
    diags: list[Diagnostic] = []
    for (where_path, in_union), items in groups.items():
        if in_union:
            deep = [it for it in items if len(it[1]) > len(where_path)]
            if deep:
                items = deep
            elif len(items) > 1:
                where = ".".join(str(p) for p in where_path)
                forms = " or ".join(dict.fromkeys(str(b) for _, _, b in items))
                msg = f"{where}: expected {forms}, got {items[0][0]['input']!r}"
                diags.append(raw.diag("E012", msg, where_path))
                continue
        diags.extend(_pydantic_diag(raw, err, path) for err, path, _ in items)
    return None, diags


def _data_path(data: Any, loc: Sequence[Any]) -> tuple[PathT, str | None, int]:
    """The path into the YAML data of a pydantic `loc`, the union branch it names, and
    how deep into the path the branch was taken."""
    path: list[str | int] = []
    branch: str | None = None
    depth = 0
    node: Any = data
    beyond = False  # past the data: a missing or unknown key
    for part in loc:
        if beyond:
            path.append(part)
        elif (isinstance(node, dict) and part in node) or (
            isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        ):
            node = node[part]
            path.append(part)
        elif isinstance(node, dict) and isinstance(part, str) and part.isidentifier():
            path.append(part)
            beyond = True
        elif isinstance(part, str) and branch is None:
            branch, depth = part, len(path)  # `int`, `list[int]`, `function-after[...]`
        elif isinstance(part, str):
            pass  # a nested union's branch
        else:
            path.append(part)
            beyond = True
    return tuple(path), branch, depth


def _pydantic_diag(raw: RawDocument, err: Any, loc: PathT) -> Diagnostic:
    where = ".".join(str(p) for p in loc)
    if err["type"] == "extra_forbidden":
        key = str(loc[-1]) if loc else ""
        parent = loc[:-1]
        allowed = _allowed_keys(raw, parent)
        hint = did_you_mean(key, allowed)
        return raw.diag("E010", f"unknown key '{key}'{hint}", loc, key=True, length=len(key))
    if err["type"] == "missing":
        return raw.diag("E011", f"missing required key '{loc[-1]}'", loc[:-1], key=True)
    msg = str(err["msg"]).removeprefix("Value error, ")
    ctx = err.get("ctx") or {}
    if err["type"] == "string_pattern_mismatch" and ctx.get("pattern") == _IDENT_PATTERN:
        msg = (
            f"{err['input']!r} is not a valid name: use letters, digits and '_', "
            "starting with a letter"
        )
    return raw.diag("E012", f"{where}: {msg}" if where else msg, loc, key=False)


def _allowed_keys(raw: RawDocument, parent: PathT) -> list[str]:
    """Field names of the model at `parent`, for did-you-mean on unknown keys."""
    model: Any = m.DOCUMENT_KINDS.get(raw.kind)
    for part in parent:
        if model is None or isinstance(part, int):
            continue
        info = model.model_fields.get(part)
        model = _model_of(info.annotation) if info is not None else None
    if model is None or not hasattr(model, "model_fields"):
        return []
    return [f.alias or n for n, f in model.model_fields.items()]


def _model_of(annotation: Any) -> Any:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()):
        found = _model_of(arg)
        if found is not None:
            return found
    return None


class _Checker(CheckContext):
    """Cross-document checks of every kind; appends diagnostics instead of raising."""

    # --- the checks ---------------------------------------------------------------------

    def run(self) -> list[Diagnostic]:
        self.check_names()
        self.check_singletons()
        self.check_state()
        for lang in self.p.of_kind(m.FeatureLanguage).values():
            self.check_features(lang)
        params = {
            d.name: self.check_parameters(d)
            for d in self.p.of_kind(m.DistributionParameters).values()
        }
        for dist in self.p.of_kind(m.Distribution).values():
            self.check_distribution(dist)
        for cls in self.p.of_kind(m.ExperienceClass).values():
            self.check_experience_class(cls, params)
        for task in self.p.of_kind(m.ControlTask).values():
            check_control_task(self, task)
        for le in self.p.of_kind(m.LearningElement).values():
            self.check_learning_element(le)
        for lp in self.p.of_kind(m.LearningProblem).values():
            self.check_learning_problem(lp, params)
        for robot in self.p.of_kind(m.Robot).values():
            self.check_robot(robot)
        for world in self.p.of_kind(m.World).values():
            self.check_world(world)
        return self.diags

    def check_names(self) -> None:
        seen: dict[str, Checked[Any]] = {}
        for doc in self.p.documents:
            first = seen.get(doc.name)
            if first is not None:
                self.err(
                    doc,
                    "E020",
                    f"'{doc.name}' is already defined at {first.raw.pos(('name',))}",
                    ("name",),
                    length=len(doc.name),
                )
            else:
                seen[doc.name] = doc

    def check_singletons(self) -> None:
        for kind, required in ((m.StateVariables, True), (m.Robot, False), (m.World, False)):
            docs = list(self.p.of_kind(kind).values())
            if required and not docs:
                where = SourcePos(self.p.files[0], 1, 1)
                self.diags.append(
                    Diagnostic("E023", f"the project needs one {kind.__name__} document", where)
                )
            for extra in docs[1:]:
                self.err(
                    extra,
                    "E023",
                    f"only one {kind.__name__} document is allowed; the first is "
                    f"'{docs[0].name}' at {docs[0].raw.pos(('name',))}",
                    ("name",),
                )

    def check_state(self) -> None:
        doc = self.p.one(m.StateVariables)
        if doc is None:
            return
        sv = doc.model
        for i, var in enumerate(sv.variables):
            path: PathT = ("variables", i)
            if var.name in self.state or var.name in ("t", "t_start"):
                self.err(
                    doc, "E020", f"state variable '{var.name}' is defined twice", (*path, "name")
                )
                continue
            self.state[var.name] = var
            unit = self.unit(doc, var.unit, (*path, "unit"))
            if unit is None:
                continue
            self.units[var.name] = unit
            self.check_meaning(doc, path, var, unit)
            if not (var.observable or var.controllable):
                self.err(
                    doc,
                    "E034",
                    f"'{var.name}' is neither observable nor controllable",
                    (*path, "name"),
                )
            if var.bounds is not None and not var.bounds[0] < var.bounds[1]:
                self.err(
                    doc,
                    "E035",
                    f"bounds {list(var.bounds)} are empty or inverted: write [low, high]",
                    (*path, "bounds"),
                )
        for i, comp in enumerate(sv.composites):
            if comp.name in self.state:
                self.err(
                    doc,
                    "E020",
                    f"'{comp.name}' is already a state variable",
                    ("composites", i, "name"),
                )
            for j, part in enumerate(comp.of):
                self.var_ref(doc, ("composites", i, "of", j), part)
        for j, name in enumerate(sv.percept_vector):
            pvar = self.var_ref(doc, ("percept_vector", j), name)
            if pvar is not None and not pvar.observable:
                self.err(
                    doc,
                    "E032",
                    f"'{name}' is in the percept vector but is not observable",
                    ("percept_vector", j),
                    length=len(name),
                )
        for j, name in enumerate(sv.control_vector):
            cvar = self.var_ref(doc, ("control_vector", j), name)
            if cvar is not None and not cvar.controllable:
                self.err(
                    doc,
                    "E033",
                    f"'{name}' is in the control signal vector but is not controllable",
                    ("control_vector", j),
                    length=len(name),
                )

    def check_meaning(
        self, doc: Checked[Any], path: PathT, var: m.StateVariable, unit: pint.Unit
    ) -> None:
        """The meaning must be one the simulator provides (rpllearn.catalog), in its units."""
        parts = catalog.parse_meaning(var.meaning)
        kinds = list(dict.fromkeys(q.quantity for q in catalog.QUANTITIES))
        if parts is None or parts[0] not in kinds:
            quantity = parts[0] if parts else var.meaning
            alias = catalog.MEANING_HINTS.get(quantity)
            hint = f"; did you mean '{alias}'?" if alias else did_you_mean(quantity, kinds)
            self.err(
                doc,
                "E030",
                f"unknown physical meaning '{var.meaning}'; write quantity(entity) with one "
                f"of: {', '.join(kinds)}{hint}",
                (*path, "meaning"),
                length=len(var.meaning),
            )
            return
        quantity, entity = parts
        if entity not in catalog.ENTITIES:
            hint = did_you_mean(entity, catalog.ENTITIES)
            self.err(
                doc,
                "E030",
                f"the simulator knows no entity '{entity}'{hint} (entities: "
                f"{', '.join(catalog.ENTITIES)})",
                (*path, "meaning"),
                length=len(var.meaning),
            )
            return
        q = catalog.role_of(quantity, entity, var.dim)
        if q is None:
            same = [c.meaning for c in catalog.QUANTITIES if c.entity == entity]
            dim = f" with dim '{var.dim}'" if var.dim else " without a dim"
            self.err(
                doc,
                "E030",
                f"the simulator provides no {quantity}({entity}){dim}; of the {entity} it "
                f"provides: {'; '.join(same)}",
                (*path, "dim" if var.dim is not None else "meaning"),
            )
            return
        world = self.p.one(m.World)
        if q.entity == "ball" and (world is None or world.model.ball is None):
            where = f"World '{world.name}'" if world else "the default World"
            self.err(
                doc,
                "E030",
                f"'{var.name}' is a quantity of the ball, but {where} has no ball: declare one "
                "under 'ball:'",
                (*path, "meaning"),
                length=len(var.meaning),
            )
        expected = q.dimension
        robot = self.p.one(m.Robot)
        mode_field = catalog.COMMAND_MODES.get(q.role)
        accelerating = (
            mode_field is not None
            and robot is not None
            and getattr(robot.model, mode_field) == "acceleration"
        )
        if accelerating and q.accel_dimension:
            expected = q.accel_dimension
        if dimension_name(unit) != expected:
            dim = f" ({var.dim})" if var.dim else ""
            self.err(
                doc,
                "E031",
                f"unit '{var.unit}' is {article(dimension_name(unit))}, but "
                f"{article(quantity)}{dim} is {article(expected)}",
                (*path, "unit"),
            )
        if q.command and var.observable and not var.controllable:
            self.err(
                doc,
                "E033",
                f"'{var.name}' is a command ({q.meaning}): declare it controllable",
                (*path, "name"),
            )
        if not q.command and var.controllable:
            self.err(
                doc,
                "E033",
                f"'{var.name}' ({q.meaning}) is perceived, not commanded: it cannot be "
                "controllable",
                (*path, "name"),
            )
        first = self.roles.setdefault(q.role, var.name)
        if first != var.name:
            self.err(
                doc,
                "E020",
                f"'{var.name}' denotes {q.meaning} like '{first}': one state variable a quantity",
                (*path, "meaning"),
            )

    def check_features(self, doc: Checked[m.FeatureLanguage]) -> None:
        env = self.base_env()
        units: dict[str, pint.Unit] = {}
        for i, feat in enumerate(doc.model.features):
            path: PathT = ("features", i)
            if feat.name in env:
                self.err(
                    doc,
                    "E020",
                    f"feature '{feat.name}' shadows a name already defined",
                    (*path, "name"),
                )
                continue
            unit = self.unit(doc, feat.unit, (*path, "unit"))
            if unit is None:
                continue
            got = self.expression(doc, (*path, "expr"), feat.expr, env, final=True)
            if got is not None and not self._fits(got, unit):
                self.err(
                    doc,
                    "E044",
                    f"feature '{feat.name}' is declared in {feat.unit} ({dimension_name(unit)}) "
                    f"but its expression is in {format_unit(got)} ({dimension_name(got)})",
                    (*path, "unit"),
                    length=len(feat.unit),
                )
            env[feat.name] = unit
            units[feat.name] = unit
        self.features[doc.name] = units

    def check_parameters(self, doc: Checked[m.DistributionParameters]) -> dict[str, pint.Unit]:
        units: dict[str, pint.Unit] = {}
        for name, spec in doc.model.parameters.items():
            path: PathT = ("parameters", name)
            if name in self.units or name in ("t", "t_start"):
                self.err(
                    doc, "E020", f"parameter '{name}' shadows a state variable", path, key=True
                )
            unit = self.unit(doc, spec.unit, (*path, "unit"))
            if unit is not None:
                units[name] = unit
            if spec.range is not None and not all(math.isfinite(v) for v in spec.range):
                self.err(doc, "E056", f"range {list(spec.range)} must be finite", (*path, "range"))
            elif spec.range is not None and not spec.range[0] < spec.range[1]:
                self.err(
                    doc,
                    "E056",
                    f"range {list(spec.range)} is empty or inverted: write [low, high]",
                    (*path, "range"),
                )
        return units

    def check_distribution(self, doc: Checked[m.Distribution]) -> None:
        params_doc = self.ref(doc, ("of",), doc.model.of, m.DistributionParameters)
        if params_doc is None:
            return
        params = params_doc.model.parameters
        before = len(self.diags)
        if doc.model.from_log is not None:
            check_log_distribution(self, doc, params)
            logged = self.p.log_values.get(doc.name)
            if len(self.diags) == before and logged:
                size = len(next(iter(logged.values())))
                self.check_collection_memory(doc, size, ("from_log",))
            return
        counts: dict[str, int] = {}
        for name, values in doc.model.values.items():
            path: PathT = ("values", name)
            spec = params.get(name)
            if spec is None:
                hint = did_you_mean(name, params)
                self.err(
                    doc, "E021", f"'{doc.model.of}' has no parameter '{name}'{hint}", path, key=True
                )
                continue
            if spec.range is not None and not (
                all(math.isfinite(v) for v in spec.range) and spec.range[0] < spec.range[1]
            ):
                continue  # the parameter's range is reported as E056
            if spec.range is None:
                self.err(
                    doc,
                    "E053",
                    f"'{name}' is constant in '{doc.model.of}' and cannot be varied",
                    path,
                    key=True,
                )
                continue
            lo, hi = spec.range
            counts[name] = self.check_values(doc, path, name, values, lo, hi, spec.unit)
        for name, spec in params.items():
            if spec.range is not None and name not in doc.model.values:
                self.err(
                    doc,
                    "E054",
                    f"parameter '{name}' has a range in '{doc.model.of}' but no values here",
                    ("values",),
                    key=True,
                )
        grouped: set[str] = set()
        for g, group in enumerate(doc.model.joint):
            path = ("joint", g)
            if len(group) < 2:
                self.err(doc, "E055", "a joint group needs at least two parameters", path)
                continue
            sizes = set()
            for j, name in enumerate(group):
                if name not in doc.model.values:
                    self.err(doc, "E055", f"'{name}' in a joint group has no values", (*path, j))
                elif name in grouped:
                    self.err(doc, "E055", f"'{name}' is in two joint groups", (*path, j))
                else:
                    grouped.add(name)
                    if name in counts:
                        sizes.add(counts[name])
            if len(sizes) > 1:
                detail = ", ".join(f"{n}: {counts[n]}" for n in group if n in counts)
                self.err(
                    doc,
                    "E055",
                    f"joint parameters vary together and need as many values each ({detail})",
                    path,
                )
        if len(self.diags) == before and counts:
            self.check_size(doc, counts)

    def check_size(self, doc: Checked[m.Distribution], counts: Mapping[str, int]) -> None:
        """The cross product of the distribution's values (joint groups zipped) is bounded,
        and so is the memory collecting it takes."""
        if set(doc.model.values) - set(counts):
            return  # a parameter whose range is in error (E056) has no count
        factors: list[tuple[str, int]] = []
        grouped: set[str] = set()
        for group in doc.model.joint:
            factors.append((f"[{', '.join(group)}]", counts[group[0]]))
            grouped.update(group)
        factors.extend((name, n) for name, n in counts.items() if name not in grouped)
        size = math.prod(n for _, n in factors)
        if size > MAX_PARAMETERIZATIONS:
            detail = " x ".join(f"{name} {n}" for name, n in factors)
            self.err(
                doc,
                "E058",
                f"{size} parameterizations ({detail}) are more than the limit of "
                f"{MAX_PARAMETERIZATIONS} for one distribution; use coarser steps, fewer "
                "values, or vary parameters jointly",
                ("values",),
                key=True,
            )
            return
        self.check_collection_memory(doc, size, ("values",))

    def check_collection_memory(self, doc: Checked[m.Distribution], size: int, path: PathT) -> None:
        """Collecting a distribution stores every recorded step of every parameterization:
        refuse one whose episodes cannot fit in this machine's memory.

        The estimate is parameterizations x recorded steps (the time-out of the experience
        class over the control cycle, else the most an episode records) x bytes a step
        (its raw row and its abstract rows), for the experience class of these parameters
        that records the least.
        """
        memory = _physical_memory()
        sv = self.p.one(m.StateVariables)
        classes = [
            c
            for c in self.p.of_kind(m.ExperienceClass).values()
            if c.model.parameters == doc.model.of
        ]
        if memory is None or sv is None or not classes:
            return
        raw = _ROW_BYTES + 8 * (len(sv.model.percept_vector) + len(sv.model.control_vector))
        cycle = self._control_cycle()
        best: tuple[int, int, int, str, str] | None = None
        for cls in classes:
            steps, why = _recorded_steps(cls.model, cycle)
            per_step = raw + sum(
                _ROW_BYTES - 8 + 8 * (len(ab.inputs) + len(ab.outputs) + len(ab.keep))
                for ab in cls.model.abstractions
            )
            need = size * steps * per_step
            if best is None or need < best[0]:
                best = (need, steps, per_step, cls.name, why)
        assert best is not None
        need, steps, per_step, cls_name, why = best
        if need > memory:
            self.err(
                doc,
                "E059",
                f"collecting '{doc.name}' with experience class '{cls_name}' would record up "
                f"to {size} parameterizations x {steps} steps ({why}) x {per_step} bytes a "
                f"step: about {_format_bytes(need)}, more than this machine's memory; use "
                "fewer parameterizations or a shorter time-out",
                path,
                key=True,
            )

    def _control_cycle(self) -> float:
        """The robot's control cycle in seconds (the default if it is not a time)."""
        robot = self.p.one(m.Robot)
        if robot is None:
            return _DEFAULT_CONTROL_CYCLE
        try:
            q = parse_quantity(robot.model.control_cycle)
        except ExprError:
            return _DEFAULT_CONTROL_CYCLE
        if dimension_name(q.unit) != "time" or not q.si > 0:
            return _DEFAULT_CONTROL_CYCLE
        return q.si

    def check_values(
        self,
        doc: Checked[Any],
        path: PathT,
        name: str,
        values: m.ValueSpec,
        lo: float,
        hi: float,
        unit: str,
    ) -> int:
        """Check one parameter's values against its range; returns how many there are."""
        tol = 1e-9 * max(1.0, abs(lo), abs(hi))

        def inside(v: float) -> bool:
            return lo - tol <= v <= hi + tol

        def check_range(r: tuple[float, float] | None, rpath: PathT) -> tuple[float, float]:
            if r is None:
                return lo, hi
            if r[0] > r[1]:
                self.err(doc, "E056", f"range {list(r)} is inverted: write [low, high]", rpath)
            for v in r:
                if not inside(v):
                    self.err(
                        doc,
                        "E050",
                        f"{v} {unit} is outside the range [{lo}, {hi}] of '{name}'",
                        rpath,
                    )
            return r

        if values.systematic is not None:
            sys_ = values.systematic
            r = check_range(sys_.range, (*path, "systematic", "range"))
            if not sys_.step > 0:
                self.err(
                    doc,
                    "E051",
                    f"step {sys_.step} of '{name}' must be positive",
                    (*path, "systematic", "step"),
                )
                return 0
            steps = (r[1] - r[0]) / sys_.step
            if not math.isfinite(steps) or steps >= MAX_VALUES:
                self.err(
                    doc,
                    "E051",
                    f"step {sys_.step} of '{name}' gives more than {MAX_VALUES} values",
                    (*path, "systematic", "step"),
                )
                return 0
            return max(0, int(steps + 1e-9) + 1)
        if values.random is not None:
            rnd = values.random
            check_range(rnd.range, (*path, "random", "range"))
            if rnd.n <= 0:
                self.err(
                    doc, "E052", f"random values of '{name}' need n > 0", (*path, "random", "n")
                )
            elif rnd.n > MAX_VALUES:
                self.err(
                    doc,
                    "E057",
                    f"{rnd.n} random values of '{name}' are more than the limit of {MAX_VALUES}",
                    (*path, "random", "n"),
                )
                return 0
            if rnd.seed is not None and not 0 <= rnd.seed <= MAX_SEED:
                self.err(
                    doc,
                    "E052",
                    f"the seed of the random values of '{name}' must be between 0 and "
                    f"{MAX_SEED} (2**63 - 1), not {rnd.seed}",
                    (*path, "random", "seed"),
                )
            if rnd.seed is None:
                self.err(
                    doc,
                    "E052",
                    f"random values of '{name}' need a seed to be reproducible",
                    (*path, "random"),
                    key=True,
                )
            return max(rnd.n, 0)
        assert values.list is not None
        for j, v in enumerate(values.list):
            if not inside(v):
                self.err(
                    doc,
                    "E050",
                    f"{v} {unit} is outside the range [{lo}, {hi}] of '{name}'",
                    (*path, "list", j),
                )
        return len(values.list)

    def check_experience_class(
        self, doc: Checked[m.ExperienceClass], params: Mapping[str, dict[str, pint.Unit]]
    ) -> None:
        cls = doc.model
        for j, task in enumerate(cls.learning_tasks):
            self.ref(doc, ("learning_tasks", j), task, m.ControlTask)
        lang = self.ref(doc, ("feature_language",), cls.feature_language, m.FeatureLanguage)
        pdoc = self.ref(doc, ("parameters",), cls.parameters, m.DistributionParameters)
        dist = self.ref(doc, ("distribution",), cls.distribution, m.Distribution)
        if dist is not None and dist.model.of != cls.parameters:
            self.err(
                doc,
                "E022",
                f"distribution '{dist.name}' is of '{dist.model.of}', not of '{cls.parameters}'",
                ("distribution",),
            )
        features = self.features.get(lang.name, {}) if lang else {}
        elements = {**self.units, **features}
        names: set[str] = set()
        for i, ab in enumerate(cls.abstractions):
            path: PathT = ("abstractions", i)
            if ab.name in names:
                self.err(doc, "E020", f"abstraction '{ab.name}' is defined twice", (*path, "name"))
            names.add(ab.name)
            members: list[str] = []
            for part in ("inputs", "outputs", "keep"):
                for j, el in enumerate(getattr(ab, part)):
                    members.append(el)
                    if lang is not None and el not in elements:
                        hint = did_you_mean(el, elements)
                        self.err(
                            doc,
                            "E040",
                            f"'{el}' is neither a state variable nor a feature of "
                            f"'{cls.feature_language}'{hint}",
                            (*path, part, j),
                            length=len(el),
                        )
            seen: set[str] = set()
            for part in ("inputs", "outputs", "keep"):
                for j, el in enumerate(getattr(ab, part)):
                    if el in seen:
                        self.err(
                            doc,
                            "E040",
                            f"'{el}' appears twice in abstraction '{ab.name}'",
                            (*path, part, j),
                        )
                    seen.add(el)
            if ab.reflect is not None and lang is not None:
                env = {**self.base_env(), **features}
                rpath: PathT = (*path, "reflect", "when")
                self.expression(doc, rpath, ab.reflect.when, env, condition=True, final=True)
                for j, el in enumerate(ab.reflect.negate):
                    if el not in members and lang is not None:
                        self.err(
                            doc,
                            "E041",
                            f"'{el}' is negated but is not part of abstraction '{ab.name}'",
                            (*path, "reflect", "negate", j),
                            length=len(el),
                        )
        if pdoc is None:
            return
        punits = params.get(pdoc.name, {})
        det = cls.detect
        for j, name in enumerate(det.parameters):
            if name not in punits:
                hint = did_you_mean(name, punits)
                self.err(
                    doc,
                    "E042",
                    f"detect parameter '{name}' is not a parameter of '{pdoc.name}'{hint}",
                    ("detect", "parameters", j),
                    length=len(name),
                )
        denv = {**self.base_env(), **{n: punits[n] for n in det.parameters if n in punits}}
        for key in ("start", "end", "informative"):
            src = getattr(det, key)
            if src is not None:
                self.expression(doc, ("detect", key), src, denv, condition=True)
        for j, fail in enumerate(det.failures):
            self.expression(doc, ("detect", "failures", j, "when"), fail.when, denv, condition=True)
        for name, text in det.restart.perturb.items():
            ppath: PathT = ("detect", "restart", "perturb", name)
            if name not in punits:
                self.err(
                    doc, "E042", f"'{name}' is not a parameter of '{pdoc.name}'", ppath, key=True
                )
            else:
                self.quantity(doc, text, ppath, punits[name])
        self.check_plan(doc, cls.collect.plan, ("collect", "plan"), punits)
        if not any(n.drive is not None for n in _walk(cls.collect.plan)):
            self.err(
                doc,
                "E043",
                "the collect plan never drives: add a 'drive' step",
                ("collect", "plan"),
                key=True,
            )

    def check_bindings(
        self,
        doc: Checked[Any],
        bindings: Mapping[str, str],
        path: PathT,
        punits: Mapping[str, pint.Unit],
        need: str,
        need_msg: str,
        plan_msg: str,
    ) -> None:
        """Plan bindings `variable: expression over parameters` (go_to poses, drive values)."""
        for var, src in bindings.items():
            sv = self.state.get(var)
            if sv is None or not getattr(sv, need):
                self.err(doc, "E043", f"{need_msg}, not '{var}'", (*path, var), key=True)
                continue
            self.expression(
                doc,
                (*path, var),
                src,
                dict(punits),
                unit=self.units.get(var),
                allowed=punits,
                unknown_code="E042",
                unknown_msg=plan_msg,
            )

    def check_plan(
        self, doc: Checked[Any], node: m.PlanNode, path: PathT, punits: Mapping[str, pint.Unit]
    ) -> None:
        env = dict(punits)
        plan_msg = f"'{{name}}' is not a parameter of '{doc.model.parameters}'"
        if node.seq is not None:
            if not node.seq:
                self.err(doc, "E043", "an empty 'seq'", (*path, "seq"))
            for i, child in enumerate(node.seq):
                self.check_plan(doc, child, (*path, "seq", i), punits)
        elif node.go_to is not None:
            gpath: PathT = (*path, "go_to")
            self.check_bindings(
                doc,
                node.go_to.pose,
                (*gpath, "pose"),
                punits,
                "observable",
                "go_to needs observable state variables",
                plan_msg,
            )
            self.quantity(doc, node.go_to.tolerance, (*gpath, "tolerance"), "length")
        elif node.drive is not None:
            self.check_bindings(
                doc,
                node.drive,
                (*path, "drive"),
                punits,
                "controllable",
                "drive sets controllable state variables",
                plan_msg,
            )
        elif node.wait is not None:
            self.expression(
                doc,
                (*path, "wait"),
                node.wait,
                env,
                unit=ureg.parse_units("s"),
                allowed=punits,
                unknown_code="E042",
                unknown_msg=plan_msg,
            )
        if node.until is not None:
            # over the state as perceived, the parameters and the time since the lane started
            self.expression(doc, (*path, "until"), node.until, {**self.base_env(), **punits},
                            condition=True)  # fmt: skip

    def check_learning_element(self, doc: Checked[m.LearningElement]) -> None:
        le = doc.model
        for what, value, options, path in (
            ("learning system", le.system, LEARNING_SYSTEMS, ("system",)),
            ("activation", le.activation, ACTIVATIONS, ("activation",)),
            (
                "learning function",
                le.learning_function.name,
                LEARNING_FUNCTIONS,
                ("learning_function", "name"),
            ),
        ):
            if value not in options:
                hint = did_you_mean(value, options)
                self.err(
                    doc,
                    "E061",
                    f"unknown {what} '{value}'{hint} (one of: {', '.join(options)})",
                    path,
                )
        hidden = le.hidden_units if isinstance(le.hidden_units, list) else [le.hidden_units]
        if not hidden or any(h < 1 for h in hidden):
            self.err(doc, "E060", "hidden units must be positive", ("hidden_units",))

    def check_learning_problem(
        self, doc: Checked[m.LearningProblem], params: Mapping[str, dict[str, pint.Unit]]
    ) -> None:
        lp = doc.model
        task = self.ref(doc, ("control_task",), lp.control_task, m.ControlTask)
        le = self.ref(doc, ("learning_element",), lp.learning_element, m.LearningElement)
        exp = lp.experiences
        cls = self.ref(doc, ("experiences", "class"), exp.experience_class, m.ExperienceClass)
        if cls is None:
            return
        abstractions = {a.name: a for a in cls.model.abstractions}
        ab = abstractions.get(exp.abstraction)
        if ab is None:
            hint = did_you_mean(exp.abstraction, abstractions)
            self.err(
                doc,
                "E021",
                f"'{cls.name}' has no abstraction '{exp.abstraction}'{hint}",
                ("experiences", "abstraction"),
            )
            return
        if exp.distribution is not None:
            dist = self.ref(doc, ("experiences", "distribution"), exp.distribution, m.Distribution)
            if dist is not None and dist.model.of != cls.model.parameters:
                self.err(
                    doc,
                    "E022",
                    f"distribution '{dist.name}' is of '{dist.model.of}', but '{cls.name}' "
                    f"is parameterized by '{cls.model.parameters}'",
                    ("experiences", "distribution"),
                )
        if not ab.outputs:
            self.err(
                doc,
                "E060",
                f"abstraction '{ab.name}' is a tuple; learning needs inputs -> outputs",
                ("experiences", "abstraction"),
            )
        if le is not None:
            for attr, got in (("inputs", len(ab.inputs)), ("outputs", len(ab.outputs))):
                declared = getattr(le.model, attr)
                if declared is not None and declared != got:
                    self.err(
                        doc,
                        "E060",
                        f"learning element '{le.name}' declares {declared} {attr}, but abstraction "
                        f"'{ab.name}' gives {got}",
                        ("learning_element",),
                    )
        if cls.model.feature_language not in self.features:
            return  # the class's unresolved feature language is reported already
        features = self.features[cls.model.feature_language]
        elements = [*ab.inputs, *ab.outputs, *ab.keep]
        eunits = {e: features.get(e, self.units.get(e)) for e in elements}
        env = {k: v for k, v in eunits.items() if v is not None}
        sel = exp.selection
        spath: PathT = ("experiences", "selection")
        if sel.where is not None:
            self.expression(
                doc,
                (*spath, "where"),
                sel.where,
                env,
                condition=True,
                allowed=elements,
                unknown_code="E062",
                unknown_msg=f"'{{name}}' is not an element of abstraction '{ab.name}'",
            )
        if sel.most_efficient is not None:
            me = sel.most_efficient
            if me.by not in elements:
                self.err(
                    doc,
                    "E062",
                    f"'{me.by}' is not an element of abstraction '{ab.name}'",
                    (*spath, "most_efficient", "by"),
                )
            for name, text in me.cells.items():
                cpath: PathT = (*spath, "most_efficient", "cells", name)
                if name not in ab.inputs:
                    self.err(
                        doc,
                        "E062",
                        f"cells divide the inputs of '{ab.name}'; '{name}' is not one",
                        cpath,
                        key=True,
                    )
                elif env.get(name) is not None:
                    q = self.quantity(doc, text, cpath, env[name])
                    if q is not None and q.value <= 0:
                        self.err(doc, "E051", f"cell size '{text}' must be positive", cpath)
        if task is not None:
            self.check_routine_inputs(doc, task.model, ab, cls.model.feature_language)

    def check_routine_inputs(
        self, doc: Checked[Any], task: m.ControlTask, ab: m.Abstraction, language: str
    ) -> None:
        """A learned routine computes its inputs from the current state and the task's goal."""
        bound = {g.binds for g in task.goal.values()}
        lang = self.p.of_kind(m.FeatureLanguage).get(language)
        if lang is None or not bound <= set(self.state):
            return  # an unknown language or goal variable is reported already
        feats = {f.name: i for i, f in enumerate(lang.model.features)}
        for el in ab.inputs:
            if el not in feats:
                continue
            missing = sorted(self._goal_needs(lang, el, feats) - bound)
            if missing:
                self.err(
                    doc,
                    "E060",
                    f"input '{el}' of abstraction '{ab.name}' needs {', '.join(missing)} at the "
                    f"goal, which control task '{task.name}' does not bind",
                    ("control_task",),
                )

    def _goal_needs(
        self, lang: Checked[m.FeatureLanguage], name: str, feats: Mapping[str, int]
    ) -> set[str]:
        expr = self.p.exprs.get((lang.name, ("features", feats[name], "expr")))
        if expr is None:
            return set()
        needs: set[str] = set()
        for used in names_used(expr):
            if used in feats:
                needs |= self._goal_needs(lang, used, feats)
            elif used in self.units or used in ("t", "t_start"):
                needs.add(used)
        return needs

    def check_robot(self, doc: Checked[m.Robot]) -> None:
        for fieldname, dim in ROBOT_FIELDS.items():
            q = self.quantity(doc, getattr(doc.model, fieldname), (fieldname,), dim)
            if q is not None and q.value < 0:
                self.err(doc, "E045", f"{fieldname} must not be negative", (fieldname,))
            elif (
                q is not None
                and q.value == 0
                and fieldname in ("control_cycle", "wheel_base", "max_wheel_speed")
            ):
                self.err(doc, "E045", f"{fieldname} must be positive", (fieldname,))

    def check_world(self, doc: Checked[m.World]) -> None:
        for fieldname in ("x_range", "y_range"):
            lo_hi = [
                self.quantity(doc, v, (fieldname, j), "length")
                for j, v in enumerate(getattr(doc.model, fieldname))
            ]
            lo, hi = lo_hi
            if lo is not None and hi is not None and not lo.si < hi.si:
                self.err(doc, "E056", f"{fieldname} is empty or inverted", (fieldname,))
        ball = doc.model.ball
        for fieldname, dim in BALL_FIELDS.items() if ball is not None else ():
            path: PathT = ("ball", fieldname)
            q = self.quantity(doc, getattr(ball, fieldname), path, dim)
            if q is not None and not q.value > 0 and fieldname != "perception_noise":
                self.err(doc, "E045", f"the ball's {fieldname} must be positive", path)
            elif q is not None and q.value < 0:
                self.err(doc, "E045", f"the ball's {fieldname} must not be negative", path)


_ROW_BYTES = 8 + 4 + 8  # a raw step row's episode id, step and time


def _physical_memory() -> int | None:
    """This machine's physical memory in bytes, if the system tells."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None
    return pages * size if pages > 0 and size > 0 else None


def _recorded_steps(cls: m.ExperienceClass, cycle: float) -> tuple[int, str]:
    """The most steps an episode of the class records, and why."""
    limits = []
    for fail in cls.detect.failures:
        try:
            limit = _time_limit(parse_expr(fail.when))
        except ExprError:
            continue  # reported by the experience class's checks
        if limit is not None:
            limits.append((limit, fail.when))
    if limits:
        limit, when = min(limits)
        steps = min(MAX_EPISODE_STEPS, int(limit / cycle + 1e-9) + 1)
        return steps, f"its time-out '{when}' at a {cycle:g} s control cycle"
    return (
        MAX_EPISODE_STEPS,
        f"it has no time-out such as 't - t_start > 10 s': at most {MAX_EPISODE_STEPS} an episode",
    )


def _time_limit(expr: Expr) -> float | None:
    """The seconds after which `t - t_start > limit` (or `>=`, or `limit < t - t_start`)
    holds, in a condition or any branch of an `or`; None if it is not of that form."""
    if isinstance(expr, BoolOp) and expr.op == "or":
        found = [x for x in map(_time_limit, expr.values) if x is not None]
        return min(found) if found else None
    if not isinstance(expr, Compare) or len(expr.ops) != 1:
        return None
    (op,), (left, right) = expr.ops, expr.operands
    if op in ("<", "<="):
        left, right = right, left
    elif op not in (">", ">="):
        return None
    elapsed = (
        isinstance(left, Binary)
        and left.op == "-"
        and isinstance(left.left, Name)
        and left.left.id == "t"
        and isinstance(left.right, Name)
        and left.right.id == "t_start"
    )
    if not elapsed or not isinstance(right, Num) or right.unit is None:
        return None
    try:
        unit = parse_unit(right.unit)
    except ExprError:
        return None
    if dimension_name(unit) != "time":
        return None
    return max(0.0, right.value * si_factor(unit))


def _format_bytes(n: int) -> str:
    value = float(n)
    for unit in ("bytes", "kB", "MB", "GB", "TB", "PB"):
        if value < 1000 or unit == "PB":
            return f"{value:.0f} {unit}" if unit == "bytes" else f"{value:.1f} {unit}"
        value /= 1000
    raise AssertionError("unreachable")  # pragma: no cover


def _walk(node: m.PlanNode) -> Iterable[m.PlanNode]:
    yield node
    for child in node.seq or []:
        yield from _walk(child)
