"""Abstract experiences as SQL views over the raw steps: what every abstraction computes.

An abstraction's rows are a function of its episode's raw steps, so the database computes
them when they are read instead of storing them: one view per abstraction of every
experience class, over the raw steps of the class's informative episodes. A view computes
what the generated numpy abstraction (`experience_<class>.ABSTRACTIONS`) computes from
the same stored values, operation for operation (see `rpllearn.spec.expr.sql`): the values
in SI, the initial state (the episode's step 0) and the final one (its last step), each
feature from the ones before it, the reflection's sign, and each element in its declared
unit.
"""

from __future__ import annotations

from rpllearn.compiler.ir import AbstractionIR, ExperienceClassIR, ProjectIR
from rpllearn.spec.expr.sql import MACROS, NAN, emit_sql, sql_number, sql_quote, sql_text

__all__ = ["abstract_view_sql", "macro_ddl"]


def macro_ddl() -> list[str]:
    """The statements that (re)create the macros the views call."""
    return [f"CREATE OR REPLACE MACRO {name}({args}) AS {body}" for name, args, body in MACROS]


def abstract_view_sql(ir: ProjectIR, cls: ExperienceClassIR, ab: AbstractionIR) -> str:
    """The SELECT of an abstraction's rows: `episode_id`, `step`, then its elements."""
    q = sql_quote
    recorded = set(ir.raw_columns)
    factor = {v.name: v.si_factor for v in ir.variables}
    language = ir.language(cls.language)
    # Every name an expression of the view may read, as a column of the layers below.
    columns: dict[str, str] = {"t": "t", "t_start": "t_start", "initial(t)": "t_start"}
    state = []
    for v in ir.variables:
        value = q(v.name) if v.si_factor == 1.0 else f"({q(v.name)} * {sql_number(v.si_factor)})"
        state.append(f"{value if v.name in recorded else NAN} AS {q('s_' + v.name)}")
        columns[v.name] = q("s_" + v.name)
    initial = sorted(n for n in ir.initial_names if n in factor)
    final = sorted(n for n in ir.final_names if n in factor)
    columns.update({f"initial({n})": q("s0_" + n) for n in initial})
    columns.update({f"final({n})": q("sf_" + n) for n in final})
    columns["final(t)"] = "tf"
    layers = [
        "raw AS (SELECT r.* FROM raw_steps AS r JOIN episodes AS e "
        "ON r.episode_id = e.episode_id "
        f"WHERE e.informative AND e.experience_class = {sql_text(cls.name)})",
        f"s AS (SELECT episode_id, step, t, 0.0e0 AS t_start, {', '.join(state)} FROM raw)",
    ]
    joined = "s"
    if initial:
        picks = ", ".join(f"{q('s_' + n)} AS {q('s0_' + n)}" for n in initial)
        layers.append(f"s0 AS (SELECT episode_id, {picks} FROM s WHERE step = 0)")
        joined += " JOIN s0 USING (episode_id)"
    if ir.final_names:
        last = [f"arg_max({q('s_' + n)}, step) AS {q('sf_' + n)}" for n in final]
        picks = ", ".join([*last, "arg_max(t, step) AS tf"])
        layers.append(f"sf AS (SELECT episode_id, {picks} FROM s GROUP BY episode_id)")
        joined += " JOIN sf USING (episode_id)"
    layers.append(f"f0 AS (SELECT * FROM {joined})")
    # Each feature may read the ones before it: one layer a feature.
    for i, feat in enumerate(language.features, start=1):
        assert feat.expr.tree is not None
        text = emit_sql(feat.expr.tree, columns)
        layers.append(f"f{i} AS (SELECT *, {text} AS {q('f_' + feat.name)} FROM f{i - 1})")
        columns[feat.name] = q("f_" + feat.name)
    top = f"f{len(language.features)}"
    sign = ""
    if ab.reflect_when is not None:
        assert ab.reflect_when.tree is not None
        cond = emit_sql(ab.reflect_when.tree, columns)
        sign = f"(CASE WHEN {cond} THEN -1.0e0 ELSE 1.0e0 END)"
    elements = []
    for e in ab.elements:
        value = q(("f_" if e.source == "feature" else "s_") + e.name)
        if e.name in ab.negate:
            value = f"({sign} * {value})"
        if e.si_factor != 1.0:
            value = f"({value} / {sql_number(e.si_factor)})"
        elements.append(f"{value} AS {q(e.name)}")
    return f"WITH {', '.join(layers)} SELECT episode_id, step, {', '.join(elements)} FROM {top}"
