"""Lower a checked spec project to the resolved IR (SI units, names bound)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pint

from rpllearn import catalog
from rpllearn.compiler.ir import (
    AbstractionIR,
    BallIR,
    ControlTaskIR,
    DetectIR,
    DistributionIR,
    ElementIR,
    EvaluationIR,
    ExperienceClassIR,
    ExprIR,
    FailureIR,
    FeatureIR,
    GoalIR,
    LanguageIR,
    LearningElementIR,
    LearningProblemIR,
    MetricIR,
    ParameterIR,
    PlanIR,
    ProjectIR,
    RobotIR,
    RoutineIR,
    SelectionIR,
    ValuesIR,
    VariableIR,
)
from rpllearn.diagnostics import SourcePos
from rpllearn.spec import models as m
from rpllearn.spec.check_task import robot_si, variable_role
from rpllearn.spec.expr import (
    check_expr,
    emit_numpy,
    final_names_used,
    initial_names_used,
    names_used,
)
from rpllearn.spec.project import Checked, PathT, SpecProject, parse_quantity
from rpllearn.spec.sampling import Draw, DrawKind, Target
from rpllearn.spec.units import format_unit, parse_unit, si_factor, ureg

__all__ = ["lower", "name_map"]

_SECOND = ureg.parse_units("s")


def name_map(
    state: Sequence[str],
    params: Sequence[str] = (),
    features: Sequence[str] = (),
    goal: Sequence[str] = (),
    feature_prefix: str = "f.",
) -> dict[str, str]:
    """How generated code spells each name: `s.x`, `s0.x` for initial(x), `p.x`, `f.d`, `g.x`."""
    names: dict[str, str] = {"t": "t", "t_start": "t_start"}
    for n in state:
        names[n] = f"s.{n}"
        names[f"initial({n})"] = f"s0.{n}"
        names[f"final({n})"] = f"sf.{n}"
    names["initial(t)"] = "t_start"
    names.update({n: f"p.{n}" for n in params})
    names.update({n: f"{feature_prefix}{n}" for n in features})
    names.update({n: f"g.{n}" for n in goal})
    return names


class _Lowerer:
    def __init__(self, project: SpecProject) -> None:
        self.p = project
        sv_doc = project.one(m.StateVariables)
        assert sv_doc is not None  # the checker requires one
        self.sv = sv_doc
        self.units: dict[str, pint.Unit] = {
            v.name: parse_unit(v.unit) for v in sv_doc.model.variables
        }
        self.units["t"] = _SECOND
        self.units["t_start"] = _SECOND
        self.state_names = [v.name for v in sv_doc.model.variables]
        self.feature_units: dict[str, dict[str, pint.Unit]] = {}
        # Read as initial(name) by an expression evaluated on experiences (features,
        # reflections, the critic): abstraction gathers the episode-start values of these.
        self.initial_names: set[str] = set()
        self.final_names: set[str] = set()  # read as final(name): gathered from the last step
        self.on_experiences = True

    def expr(
        self,
        doc: Checked[Any],
        path: Sequence[str | int],
        env: Mapping[str, pint.Unit],
        names: Mapping[str, str],
    ) -> ExprIR:
        parsed = self.p.expr(doc, path)
        typ = check_expr(parsed, env)
        source = _get(doc.model, path)
        pos = doc.raw.pos(tuple(path))
        initial = tuple(initial_names_used(parsed))
        if self.on_experiences:
            self.initial_names.update(initial)
            self.final_names.update(final_names_used(parsed))
        return ExprIR(
            source=source,
            python=emit_numpy(parsed, env, names),
            names=tuple(names_used(parsed)),
            initial_names=initial,
            unit="" if typ.is_bool or typ.unit is None else format_unit(typ.unit),
            is_bool=typ.is_bool,
            file=pos.file,
            line=pos.line,
            tree=parsed,
            final_names=tuple(final_names_used(parsed)),
        )

    def variables(self) -> tuple[VariableIR, ...]:
        out = []
        for v in self.sv.model.variables:
            quantity, _, rest = v.meaning.partition("(")
            quantity = quantity.strip()
            entity = rest.rstrip(") ").strip()
            unit = self.units[v.name]
            f = si_factor(unit)
            simulated = variable_role(v)
            out.append(
                VariableIR(
                    name=v.name,
                    quantity=quantity,
                    entity=entity,
                    dim=v.dim,
                    unit=v.unit,
                    si_factor=f,
                    observable=v.observable,
                    controllable=v.controllable,
                    bounds_si=(v.bounds[0] * f, v.bounds[1] * f) if v.bounds else None,
                    role=simulated.role if simulated is not None else None,
                )
            )
        return tuple(out)

    def languages(self) -> tuple[LanguageIR, ...]:
        out = []
        for doc in self.p.of_kind(m.FeatureLanguage).values():
            env = dict(self.units)
            feats: list[FeatureIR] = []
            done: list[str] = []
            for i, feat in enumerate(doc.model.features):
                names = name_map(self.state_names, features=done, feature_prefix="f_")
                e = self.expr(doc, ("features", i, "expr"), env, names)
                unit = parse_unit(feat.unit)
                feats.append(FeatureIR(feat.name, feat.unit, si_factor(unit), e))
                env[feat.name] = unit
                done.append(feat.name)
            self.feature_units[doc.name] = {f.name: parse_unit(f.unit) for f in doc.model.features}
            out.append(LanguageIR(doc.name, tuple(feats)))
        return tuple(out)

    def param_units(self, name: str) -> dict[str, pint.Unit]:
        doc = self.p.get(m.DistributionParameters, name)
        return {n: parse_unit(s.unit) for n, s in doc.model.parameters.items()}

    def parameters(self, name: str) -> tuple[ParameterIR, ...]:
        doc = self.p.get(m.DistributionParameters, name)
        out = []
        for n, spec in doc.model.parameters.items():
            f = si_factor(parse_unit(spec.unit))
            out.append(
                ParameterIR(
                    name=n,
                    unit=spec.unit,
                    si_factor=f,
                    constant_si=None if spec.constant is None else spec.constant * f,
                    range_si=None if spec.range is None else (spec.range[0] * f, spec.range[1] * f),
                )
            )
        return tuple(out)

    def distributions(self) -> tuple[DistributionIR, ...]:
        out = []
        for doc in self.p.of_kind(m.Distribution).values():
            params = self.parameters(doc.model.of)
            by_name = {p.name: p for p in params}
            declared = self.p.get(m.DistributionParameters, doc.model.of).model.parameters
            if doc.model.from_log is not None:
                # one parameterization per logged episode: lists that vary together
                logged = self.p.log_values[doc.name]
                values = [
                    ValuesIR(
                        name,
                        "list",
                        values=tuple(v * by_name[name].si_factor for v in vs),
                        declared=vs,
                        factor=by_name[name].si_factor,
                    )
                    for name, vs in logged.items()
                ]
                group = tuple(logged)
                out.append(DistributionIR(doc.name, doc.model.of, params, tuple(values), (group,)))
                continue
            values = []
            for name, spec in doc.model.values.items():
                f = by_name[name].si_factor
                own = declared[name].range  # the default range of systematic and random values
                if spec.systematic is not None:
                    r = spec.systematic.range or own
                    assert r is not None  # the checker requires a range
                    step = spec.systematic.step
                    values.append(
                        ValuesIR(
                            name,
                            "systematic",
                            lo=r[0] * f,
                            hi=r[1] * f,
                            step=step * f,
                            declared=(r[0], r[1], step),
                            factor=f,
                        )
                    )
                elif spec.random is not None:
                    r = spec.random.range or own
                    assert r is not None
                    values.append(
                        ValuesIR(
                            name,
                            "random",
                            lo=r[0] * f,
                            hi=r[1] * f,
                            n=spec.random.n,
                            seed=spec.random.seed or 0,  # the checker requires a seed
                            declared=(r[0], r[1]),
                            factor=f,
                        )
                    )
                else:
                    assert spec.list is not None
                    values.append(
                        ValuesIR(
                            name,
                            "list",
                            values=tuple(v * f for v in spec.list),
                            declared=tuple(spec.list),
                            factor=f,
                        )
                    )
            joint = {n: tuple(g) for g in doc.model.joint for n in g}
            groups: list[tuple[str, ...]] = []
            for name in doc.model.values:
                group = joint.get(name, (name,))
                if group not in groups:
                    groups.append(group)
            out.append(DistributionIR(doc.name, doc.model.of, params, tuple(values), tuple(groups)))
        return tuple(out)

    def element_ir(self, name: str, features: Mapping[str, pint.Unit]) -> ElementIR:
        if name in features:
            u = features[name]
            text = self._feature_unit_text(name)
            return ElementIR(name, text, si_factor(u), "feature")
        var = next(v for v in self.sv.model.variables if v.name == name)
        return ElementIR(name, var.unit, si_factor(self.units[name]), "state")

    def _feature_unit_text(self, name: str) -> str:
        for doc in self.p.of_kind(m.FeatureLanguage).values():
            for f in doc.model.features:
                if f.name == name:
                    return f.unit
        raise KeyError(name)

    def classes(self) -> tuple[ExperienceClassIR, ...]:
        out = []
        for doc in self.p.of_kind(m.ExperienceClass).values():
            cls = doc.model
            features = self.feature_units[cls.feature_language]
            punits = self.param_units(cls.parameters)
            abstractions = []
            for i, ab in enumerate(cls.abstractions):
                elements = tuple(
                    self.element_ir(e, features) for e in (*ab.inputs, *ab.outputs, *ab.keep)
                )
                reflect = None
                if ab.reflect is not None:
                    env = {**self.units, **features}
                    names = name_map(self.state_names, features=list(features))
                    reflect = self.expr(doc, ("abstractions", i, "reflect", "when"), env, names)
                abstractions.append(
                    AbstractionIR(
                        ab.name,
                        tuple(ab.inputs),
                        tuple(ab.outputs),
                        tuple(ab.keep),
                        elements,
                        reflect,
                        tuple(ab.reflect.negate) if ab.reflect else (),
                    )
                )
            det = cls.detect
            denv = {**self.units, **{n: punits[n] for n in det.parameters}}
            dnames = name_map(self.state_names, params=det.parameters)
            failures = tuple(
                FailureIR(
                    f.name,
                    self.expr(doc, ("detect", "failures", j, "when"), denv, dnames),
                    f.handler,
                )
                for j, f in enumerate(det.failures)
            )
            detect = DetectIR(
                parameters=tuple(det.parameters),
                start=self.expr(doc, ("detect", "start"), denv, dnames),
                end=self.expr(doc, ("detect", "end"), denv, dnames),
                failures=failures,
                informative=(
                    self.expr(doc, ("detect", "informative"), denv, dnames)
                    if det.informative is not None
                    else None
                ),
                max_attempts=det.restart.max_attempts,
                perturb_si=tuple((n, parse_quantity(q).si) for n, q in det.restart.perturb.items()),
            )
            plan = self.plan(doc, cls.collect.plan, ("collect", "plan"), punits)
            out.append(
                ExperienceClassIR(
                    name=cls.name,
                    learning_tasks=tuple(cls.learning_tasks),
                    language=cls.feature_language,
                    parameters=cls.parameters,
                    distribution=cls.distribution,
                    abstractions=tuple(abstractions),
                    detect=detect,
                    plan=plan,
                )
            )
        return tuple(out)

    def plan(
        self,
        doc: Checked[Any],
        node: m.PlanNode,
        path: tuple[str | int, ...],
        punits: Mapping[str, pint.Unit],
    ) -> PlanIR:
        names = name_map((), params=list(punits))
        env = dict(punits)
        if node.seq is not None:
            children = tuple(
                self.plan(doc, c, (*path, "seq", i), punits) for i, c in enumerate(node.seq)
            )
            return PlanIR("seq", children=children)
        if node.go_to is not None:
            bindings = tuple(
                (var, self.expr(doc, (*path, "go_to", "pose", var), env, names))
                for var in node.go_to.pose
            )
            return PlanIR(
                "go_to",
                bindings=bindings,
                via=node.go_to.via,
                tolerance_si=parse_quantity(node.go_to.tolerance).si,
            )
        until = None
        if node.until is not None:
            uenv = {**self.units, **punits}
            unames = name_map(self.state_names, params=list(punits))
            until = self.expr(doc, (*path, "until"), uenv, unames)
        if node.drive is not None:
            bindings = tuple(
                (var, self.expr(doc, (*path, "drive", var), env, names)) for var in node.drive
            )
            return PlanIR("drive", bindings=bindings, until=until)
        duration = None
        if node.wait is not None:
            duration = self.expr(doc, (*path, "wait"), env, names)
        return PlanIR("wait", duration=duration, until=until)

    def tasks(self) -> tuple[ControlTaskIR, ...]:
        self.on_experiences = False  # a control task's expressions run in its evaluation
        try:
            return self._tasks()
        finally:
            self.on_experiences = True

    def _tasks(self) -> tuple[ControlTaskIR, ...]:
        out = []
        for doc in self.p.of_kind(m.ControlTask).values():
            task = doc.model
            goal = tuple(
                GoalIR(n, g.binds, g.unit, si_factor(parse_unit(g.unit)))
                for n, g in task.goal.items()
            )
            goal_units = {g.name: parse_unit(g.unit) for g in goal}
            env = {**self.units, **goal_units}
            names = name_map(self.state_names, goal=[g.name for g in goal])
            conds = {
                part: tuple(
                    (c.name, self.expr(doc, (part, j, "when"), env, names))
                    for j, c in enumerate(getattr(task, part))
                )
                for part in ("success", "failure")
            }
            routines = tuple(
                self.routine(doc, r, ("routines", j), f"{task.name}__r{j}", env, names, r.name)
                for j, r in enumerate(task.routines)
            )
            evaluation = None
            if task.evaluation is not None:
                evaluation = self.evaluation(doc, task.evaluation, goal_units)
            out.append(
                ControlTaskIR(
                    task.name,
                    goal,
                    tuple(task.percepts),
                    tuple(task.controls),
                    conds["success"],
                    conds["failure"],
                    routines,
                    evaluation,
                )
            )
        return tuple(out)

    def routine(
        self,
        doc: Checked[m.ControlTask],
        r: m.Routine | m.RoutineStep,
        path: PathT,
        fn: str,
        env: Mapping[str, pint.Unit],
        names: Mapping[str, str],
        name: str,
    ) -> RoutineIR:
        """One routine; expressions read the state (`s`), the goal (`g`) and parameters."""
        until = None
        if isinstance(r, m.RoutineStep) and r.until is not None:
            until = self.expr(doc, (*path, "until"), env, names)
        if r.programmed is not None:
            params = catalog.PROGRAMMED_ROUTINES[r.programmed].defaults()
            params.update({k: parse_quantity(q).si for k, q in r.parameters.items()})
            return RoutineIR(
                name,
                "programmed",
                fn,
                programmed=r.programmed,
                subtask=r.subtask,
                parameters_si=tuple(params.items()),
                until=until,
            )
        if r.learned_from is not None:
            return RoutineIR(name, "learned", fn, learned_from=tuple(r.learned_from), until=until)
        if r.outputs is not None:
            quantities = {k: parse_quantity(q) for k, q in r.parameters.items()}
            penv = {**env, **{k: q.unit for k, q in quantities.items()}}
            pnames = {**names, **{k: f"{fn}__p_{k}" for k in quantities}}
            outputs = tuple(
                (var, self.expr(doc, (*path, "outputs", var), penv, pnames)) for var in r.outputs
            )
            return RoutineIR(
                name,
                "expression",
                fn,
                parameters_si=tuple((k, q.si) for k, q in quantities.items()),
                outputs=outputs,
                until=until,
            )
        assert r.sequence is not None
        steps = tuple(
            self.routine(doc, step, (*path, "sequence", i), f"{fn}_s{i}", env, names, f"{name}.{i}")
            for i, step in enumerate(r.sequence)
        )
        return RoutineIR(name, "sequence", fn, steps=steps, until=until)

    def evaluation(
        self, doc: Checked[m.ControlTask], ev: m.Evaluation, goal_units: Mapping[str, pint.Unit]
    ) -> EvaluationIR:
        """The declared test tasks (draws interpreted by the sampler) and generated metrics."""
        limits = {lim.name: ureg.parse_units(lim.unit) for lim in catalog.ROBOT_LIMITS}
        limits = {k: u for k, u in limits.items() if k not in self.units and k not in goal_units}
        draws: list[Draw] = []
        positions: dict[PathT, SourcePos] = {}
        sections: tuple[tuple[Target, dict[str, m.DrawSpec]], ...] = (
            ("draw", ev.draw),
            ("initial", ev.initial),
            ("goal", ev.goal),
        )
        for target, values in sections:
            for name, spec in values.items():
                path: PathT = ("evaluation", target, name)
                positions[path] = doc.raw.pos(path)
                draws.append(_draw(self.p, doc, name, target, spec, path))
        base = {**self.units, **goal_units, **limits}
        aux_units: dict[str, pint.Unit] = {}
        for d in draws:
            if d.target == "draw":
                aux_units[d.name] = _draw_unit(ev.draw[d.name], d, {**base, **aux_units})
        require = []
        for j in range(len(ev.require)):
            path = ("evaluation", "require", j)
            positions[path] = doc.raw.pos(path)
            names = {k: k for k in (*base, *aux_units)}
            names.update({f"initial({v})": f"s0.{v}" for v in self.state_names})
            require.append(self.expr(doc, path, {**base, **aux_units}, names))
        metric_env = {**base, "time_limit": _SECOND}
        names = name_map(self.state_names, goal=list(goal_units))
        names.update({k: f"LIMITS.{k}" for k in limits})
        names.update({f"final({v})": f"s.{v}" for v in self.state_names})  # s is the end
        names["time_limit"] = "time_limit"
        metrics = []
        for j, metric in enumerate(ev.metrics):
            path = ("evaluation", "metrics", j)
            unit = parse_unit(metric.unit)

            def part(key: str, given: str | None, path: PathT = path) -> ExprIR | None:
                if given is None:
                    return None
                return self.expr(doc, (*path, key), metric_env, names)

            expr = part("expr", metric.expr)
            assert expr is not None
            metrics.append(
                MetricIR(
                    metric.name,
                    metric.unit,
                    si_factor(unit),
                    expr,
                    part("on_failure", metric.on_failure),
                    part("lower_bound", metric.lower_bound),
                )
            )
        settable = tuple(
            v.name
            for v in self.sv.model.variables
            if v.observable and (q := variable_role(v)) is not None and q.settable
        )
        return EvaluationIR(
            tasks=ev.tasks,
            seed=ev.seed,
            time_limit=parse_quantity(ev.time_limit).si,
            draws=tuple(draws),
            require=tuple(require),
            metrics=tuple(metrics),
            settable=settable,
            positions=positions,
        )

    def elements(self) -> tuple[LearningElementIR, ...]:
        out = []
        for doc in self.p.of_kind(m.LearningElement).values():
            le = doc.model
            lf = le.learning_function
            hidden = le.hidden_units if isinstance(le.hidden_units, list) else [le.hidden_units]
            out.append(
                LearningElementIR(
                    le.name,
                    le.system,
                    tuple(hidden),
                    le.cycles,
                    le.activation,
                    lf.name,
                    lf.delta0,
                    lf.delta_max,
                    lf.delta_min,
                    lf.eta_minus,
                    lf.eta_plus,
                    lf.alpha,
                    lf.learning_rate,
                    le.validation_fraction,
                    le.seed,
                )
            )
        return tuple(out)

    def problems(self) -> tuple[LearningProblemIR, ...]:
        out = []
        for doc in self.p.of_kind(m.LearningProblem).values():
            lp = doc.model
            exp = lp.experiences
            cls = self.p.get(m.ExperienceClass, exp.experience_class).model
            ab = next(a for a in cls.abstractions if a.name == exp.abstraction)
            features = self.feature_units[cls.feature_language]
            elements = [*ab.inputs, *ab.outputs, *ab.keep]
            env = {e: features.get(e, self.units.get(e)) for e in elements}
            env_units = {k: v for k, v in env.items() if v is not None}
            where = None
            if exp.selection.where is not None:
                names = {e: e for e in elements}
                where = self.expr(doc, ("experiences", "selection", "where"), env_units, names)
            me = exp.selection.most_efficient
            out.append(
                LearningProblemIR(
                    name=lp.name,
                    control_task=lp.control_task,
                    experience_class=exp.experience_class,
                    abstraction=exp.abstraction,
                    distribution=exp.distribution or cls.distribution,
                    selection=SelectionIR(
                        where=where,
                        by=me.by if me else None,
                        cells_si=tuple((n, parse_quantity(q).si) for n, q in me.cells.items())
                        if me
                        else (),
                    ),
                    learning_element=lp.learning_element,
                )
            )
        return tuple(out)

    def robot(self) -> RobotIR:
        robot = self.p.one(m.Robot)
        world = self.p.one(m.World)
        r = robot.model if robot else m.Robot(kind="Robot", name="pioneer_default")
        w = world.model if world else m.World(kind="World", name="field_default")

        def si(text: str) -> float:
            return parse_quantity(text).si

        cycle = si(r.control_cycle)
        fields = robot_si(r)
        assert fields is not None  # the checker parsed every quantity
        return RobotIR(
            name=r.name,
            control_cycle=cycle,
            wheel_base=si(r.wheel_base),
            max_wheel_speed=si(r.max_wheel_speed),
            max_trans_accel=si(r.max_trans_accel),
            max_rot_accel=si(r.max_rot_accel),
            latency_cycles=round(si(r.command_latency) / cycle),
            actuation_noise=r.actuation_noise,
            perception_noise_xy=si(r.perception_noise_xy),
            perception_noise_theta=si(r.perception_noise_theta),
            perception_noise_v=si(r.perception_noise_v),
            perception_noise_omega=si(r.perception_noise_omega),
            field_x=(si(w.x_range[0]), si(w.x_range[1])),
            field_y=(si(w.y_range[0]), si(w.y_range[1])),
            limits=tuple((lim.name, lim.derive(fields)) for lim in catalog.ROBOT_LIMITS),
            trans_command=r.trans_command,
            rot_command=r.rot_command,
            robot_radius=fields["robot_radius"],
            kick_reach=fields["kick_reach"],
            kick_angle=fields["kick_angle"],
            max_kick_speed=fields["max_kick_speed"],
            ball=None
            if w.ball is None
            else BallIR(
                radius=si(w.ball.radius),
                rolling_friction=si(w.ball.rolling_friction),
                wall_restitution=w.ball.wall_restitution,
                perception_noise=si(w.ball.perception_noise),
            ),
        )

    def project(self, name: str) -> ProjectIR:
        variables = self.variables()
        languages = self.languages()
        classes = self.classes()
        distributions = self.distributions()
        tasks = self.tasks()
        elements = self.elements()
        problems = self.problems()
        return ProjectIR(
            name=name,
            sha256=self.p.sha256,
            files=self.p.files,
            state_name=self.sv.name,
            variables=variables,
            percept=tuple(self.sv.model.percept_vector),
            control=tuple(self.sv.model.control_vector),
            languages=languages,
            classes=classes,
            distributions=distributions,
            tasks=tasks,
            elements=elements,
            problems=problems,
            robot=self.robot(),
            initial_names=frozenset(self.initial_names),  # every expression is lowered now
            final_names=frozenset(self.final_names),
        )


def _get(model: Any, path: Sequence[str | int]) -> str:
    obj = model
    for part in path:
        obj = obj[part] if isinstance(part, int) or isinstance(obj, dict) else getattr(obj, part)
    return str(obj)


def _draw(
    project: SpecProject,
    doc: Checked[m.ControlTask],
    name: str,
    target: Target,
    spec: m.DrawSpec,
    path: PathT,
) -> Draw:
    if isinstance(spec, str):
        return Draw(name, target, "expr", (), project.expr(doc, path), path)
    kind: DrawKind
    items: tuple[str | float, ...]
    if isinstance(spec, m.Uniform):
        kind, items = "uniform", spec.uniform
    elif isinstance(spec, m.Normal):
        kind, items = "normal", spec.normal
    else:
        kind, items = "choice", tuple(spec.choice)
    values = tuple(parse_quantity(q).si for q in items)
    return Draw(name, target, kind, values, None, path)


def _draw_unit(spec: m.DrawSpec, d: Draw, env: Mapping[str, pint.Unit]) -> pint.Unit:
    """The unit of an auxiliary draw: of its first value, or of its expression."""
    if isinstance(spec, m.Uniform):
        return parse_quantity(spec.uniform[0]).unit
    if isinstance(spec, m.Normal):
        return parse_quantity(spec.normal[0]).unit
    if isinstance(spec, m.Choice):
        return parse_quantity(spec.choice[0]).unit
    assert d.expr is not None
    unit = check_expr(d.expr, env).unit
    return unit if unit is not None else ureg.parse_units("dimensionless")


def project_name(paths: Sequence[Path]) -> str:
    """The project's name: its directory name, as a Python identifier."""
    base = paths[0].resolve()
    stem = base.name if base.is_dir() else base.stem
    ident = "".join(c if c.isalnum() else "_" for c in stem).strip("_").lower() or "project"
    return ident if not ident[0].isdigit() else f"p_{ident}"


def lower(project: SpecProject, name: str) -> ProjectIR:
    """The resolved IR of a checked project."""
    return _Lowerer(project).project(name)
