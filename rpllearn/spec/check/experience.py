"""Checks of `ExperienceClass` documents: references, abstractions, detect and collect.

An experience class names its learning tasks, feature language, parameters and default
distribution; its abstractions are made of state variables and features of the language
(each once), reflected only in their own elements; the detect method's conditions read the
state and the parameters it declares; and the collect plan drives the robot, binding
observable variables in `go_to` and controllable ones in `drive` to expressions over the
parameters.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext, did_you_mean
from rpllearn.spec.project import Checked, PathT
from rpllearn.spec.units import UnitEnv, ureg

__all__ = ["check_experience_class"]

_ELEMENT_PARTS = ("inputs", "outputs", "keep")


def check_experience_class(ctx: CheckContext, doc: Checked[m.ExperienceClass]) -> None:
    """Every check of one experience class."""
    cls = doc.model
    for j, task in enumerate(cls.learning_tasks):
        ctx.ref(doc, ("learning_tasks", j), task, m.ControlTask)
    lang = ctx.ref(doc, ("feature_language",), cls.feature_language, m.FeatureLanguage)
    pdoc = ctx.ref(doc, ("parameters",), cls.parameters, m.DistributionParameters)
    dist = ctx.ref(doc, ("distribution",), cls.distribution, m.Distribution)
    if dist is not None and dist.model.of != cls.parameters:
        ctx.err(
            doc,
            "E022",
            f"distribution '{dist.name}' is of '{dist.model.of}', not of '{cls.parameters}'",
            ("distribution",),
        )
    features = ctx.features.get(lang.name, {}) if lang else {}
    names: set[str] = set()
    for i, ab in enumerate(cls.abstractions):
        path: PathT = ("abstractions", i)
        if ab.name in names:
            ctx.err(doc, "E020", f"abstraction '{ab.name}' is defined twice", (*path, "name"))
        names.add(ab.name)
        _abstraction(ctx, doc, path, ab, features if lang is not None else None)
    if pdoc is None:
        return
    punits = ctx.parameters.get(pdoc.name, {})
    _detect(ctx, doc, pdoc.name, punits)
    check_plan(ctx, doc, cls.collect.plan, ("collect", "plan"), punits)
    if not any(n.drive is not None for n in _walk(cls.collect.plan)):
        ctx.err(
            doc,
            "E043",
            "the collect plan never drives: add a 'drive' step",
            ("collect", "plan"),
            key=True,
        )


def _abstraction(
    ctx: CheckContext,
    doc: Checked[m.ExperienceClass],
    path: PathT,
    ab: m.Abstraction,
    features: UnitEnv | None,
) -> None:
    """An abstraction's elements are state variables or features (None: the language is
    unresolved, reported already), each once; its reflection negates its own elements."""
    elements = {**ctx.units, **(features or {})}
    members: list[str] = []
    for part in _ELEMENT_PARTS:
        for j, el in enumerate(getattr(ab, part)):
            members.append(el)
            if features is not None and el not in elements:
                hint = did_you_mean(el, elements)
                ctx.err(
                    doc,
                    "E040",
                    f"'{el}' is neither a state variable nor a feature of "
                    f"'{doc.model.feature_language}'{hint}",
                    (*path, part, j),
                    length=len(el),
                )
    seen: set[str] = set()
    for part in _ELEMENT_PARTS:
        for j, el in enumerate(getattr(ab, part)):
            if el in seen:
                ctx.err(
                    doc,
                    "E040",
                    f"'{el}' appears twice in abstraction '{ab.name}'",
                    (*path, part, j),
                )
            seen.add(el)
    if ab.reflect is None or features is None:
        return
    env = {**ctx.base_env(), **features}
    when: PathT = (*path, "reflect", "when")
    ctx.expression(doc, when, ab.reflect.when, env, condition=True, final=True)
    for j, el in enumerate(ab.reflect.negate):
        if el not in members:
            ctx.err(
                doc,
                "E041",
                f"'{el}' is negated but is not part of abstraction '{ab.name}'",
                (*path, "reflect", "negate", j),
                length=len(el),
            )


def _detect(
    ctx: CheckContext,
    doc: Checked[m.ExperienceClass],
    params: str,
    punits: UnitEnv,
) -> None:
    """The detect method's parameters, conditions and restart perturbations."""
    det = doc.model.detect
    for j, name in enumerate(det.parameters):
        if name not in punits:
            hint = did_you_mean(name, punits)
            ctx.err(
                doc,
                "E042",
                f"detect parameter '{name}' is not a parameter of '{params}'{hint}",
                ("detect", "parameters", j),
                length=len(name),
            )
    denv = {**ctx.base_env(), **{n: punits[n] for n in det.parameters if n in punits}}
    for key in ("start", "end", "informative"):
        src = getattr(det, key)
        if src is not None:
            ctx.expression(doc, ("detect", key), src, denv, condition=True)
    for j, fail in enumerate(det.failures):
        ctx.expression(doc, ("detect", "failures", j, "when"), fail.when, denv, condition=True)
    for name, text in det.restart.perturb.items():
        ppath: PathT = ("detect", "restart", "perturb", name)
        if name not in punits:
            ctx.err(doc, "E042", f"'{name}' is not a parameter of '{params}'", ppath, key=True)
        else:
            ctx.quantity(doc, text, ppath, punits[name])


def check_plan(
    ctx: CheckContext,
    doc: Checked[Any],
    node: m.PlanNode,
    path: PathT,
    punits: UnitEnv,
) -> None:
    """One node of a collect plan (and the nodes under it)."""
    of = f"is not a parameter of '{doc.model.parameters}'"

    def plan_msg(name: str) -> str:
        if name not in ctx.state:
            return f"'{name}' {of}"
        return (
            f"'{name}' is a state variable, and {of}: a plan step's values are expressions over "
            "the class's parameters (the state is read by an `until`, or by a control task's "
            "routine)"
        )

    if node.seq is not None:
        if not node.seq:
            ctx.err(doc, "E043", "an empty 'seq'", (*path, "seq"))
        for i, child in enumerate(node.seq):
            check_plan(ctx, doc, child, (*path, "seq", i), punits)
    elif node.go_to is not None:
        gpath: PathT = (*path, "go_to")
        need = ("observable", "go_to needs observable state variables")
        _bindings(ctx, doc, node.go_to.pose, (*gpath, "pose"), punits, need, plan_msg)
        ctx.quantity(doc, node.go_to.tolerance, (*gpath, "tolerance"), "length")
        robot = ctx.p.one(m.Robot)
        modes = (robot.model.trans_command, robot.model.rot_command) if robot else ()
        if node.go_to.via == "routine" and "acceleration" in modes:
            ctx.err(
                doc,
                "E043",
                "go_to via 'routine' steers by velocity commands, and this robot's commands "
                "include accelerations (Robot trans_command/rot_command): reach the pose with "
                "via: teleport",
                (*gpath, "via"),
            )
    elif node.drive is not None:
        need = ("controllable", "drive sets controllable state variables")
        _bindings(ctx, doc, node.drive, (*path, "drive"), punits, need, plan_msg)
    elif node.wait is not None:
        ctx.expression(
            doc,
            (*path, "wait"),
            node.wait,
            dict(punits),
            unit=ureg.parse_units("s"),
            allowed=punits,
            unknown_code="E042",
            unknown_msg=plan_msg,
        )
    if node.until is not None:
        # over the state as perceived, the parameters and the time since the lane started
        env = {**ctx.base_env(), **punits}
        ctx.expression(doc, (*path, "until"), node.until, env, condition=True)


def _bindings(
    ctx: CheckContext,
    doc: Checked[Any],
    bindings: Mapping[str, str],
    path: PathT,
    punits: UnitEnv,
    need: tuple[str, str],
    plan_msg: Callable[[str], str],
) -> None:
    """Plan bindings `variable: expression over parameters` (go_to poses, drive values);
    `need` is the flag each variable must have and the message if it has not."""
    flag, need_msg = need
    for var, src in bindings.items():
        sv = ctx.state.get(var)
        if sv is None or not getattr(sv, flag):
            ctx.err(doc, "E043", f"{need_msg}, not '{var}'", (*path, var), key=True)
            continue
        ctx.expression(
            doc,
            (*path, var),
            src,
            dict(punits),
            unit=ctx.units.get(var),
            allowed=punits,
            unknown_code="E042",
            unknown_msg=plan_msg,
        )


def _walk(node: m.PlanNode) -> Iterable[m.PlanNode]:
    """A plan node and every node under it."""
    yield node
    for child in node.seq or []:
        yield from _walk(child)
