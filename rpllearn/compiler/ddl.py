"""DuckDB DDL of the episode database, built from a typed table model and rendered once."""

from __future__ import annotations

from dataclasses import dataclass

from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.views import abstract_view_sql, macro_ddl
from rpllearn.spec.expr.sql import sql_quote as _q
from rpllearn.spec.expr.sql import sql_text as _lit

__all__ = [
    "SCHEMA_VERSION",
    "Column",
    "Table",
    "create_table_sql",
    "create_view_sql",
    "render_ddl",
    "tables",
]

#: 2: abstract experiences are views over the raw steps (1: tables of stored rows).
SCHEMA_VERSION = 2


@dataclass(frozen=True)
class Column:
    name: str
    type: str
    nullable: bool = True
    comment: str | None = None


@dataclass(frozen=True)
class Table:
    name: str
    columns: tuple[Column, ...]
    primary_key: tuple[str, ...] = ()
    comment: str | None = None
    #: A view's SELECT: its rows are computed from the stored tables when read.
    view: str | None = None

    @property
    def stored(self) -> bool:
        """Whether the table's rows are stored (not computed by a view)."""
        return self.view is None

    @property
    def source(self) -> str:
        """What a query reads the table's rows from: its name if stored, else the query of
        its view as these specs compute it (the database's own view is that of the specs of
        the last run stored)."""
        if self.view is None:
            return _q(self.name)
        cols = ", ".join(f"CAST({_q(c.name)} AS {c.type}) AS {_q(c.name)}" for c in self.columns)
        return f"(SELECT {cols} FROM ({self.view}))"

    @property
    def column_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.columns)


#: The columns that key a recorded cycle, first in `raw_steps` and in every abstract table.
_CYCLE = (Column("episode_id", "BIGINT", False), Column("step", "INTEGER", False))


def tables(ir: ProjectIR) -> tuple[Table, ...]:
    """Every table of the project's episode database, in creation order."""
    units = {v.name: v.unit for v in ir.variables}
    params = {p.name: p.unit for d in ir.distributions for p in d.parameters}
    out = [
        Table(
            "schema_version",
            (Column("version", "INTEGER", False), Column("spec_sha256", "VARCHAR", False)),
            comment="version of this schema",
        ),
        Table(
            "runs",
            (
                Column("run_id", "VARCHAR", False, "run key: class, distribution, seed"),
                Column("ordinal", "BIGINT", False, "the high 32 bits of its episode ids"),
                Column("spec_sha256", "VARCHAR", False),
                Column("rpllearn_version", "VARCHAR", False),
                Column("experience_class", "VARCHAR", False),
                Column("distribution", "VARCHAR", False),
                Column("seed", "BIGINT", False),
                Column("mode", "VARCHAR", False, "active or passive"),
                Column("source", "VARCHAR", True, "log file of a passive run"),
                Column("options", "VARCHAR", True, "collection options a resume must repeat"),
            ),
            ("run_id",),
            "provenance of each collection run",
        ),
        Table(
            "episodes",
            (
                Column("episode_id", "BIGINT", False),
                Column("run_id", "VARCHAR", False),
                Column("experience_class", "VARCHAR", False),
                Column("param_index", "BIGINT", False, "index in the distribution's enumeration"),
                *(
                    Column(f"param_{name}", "DOUBLE", True, f"parameter {name} [{unit or '1'}]")
                    for name, unit in params.items()
                ),
                Column("status", "VARCHAR", False, "succeeded, aborted or failed"),
                Column("failure", "VARCHAR", True, "failure condition or simulator fault"),
                Column("attempts", "INTEGER", False),
                Column("informative", "BOOLEAN", False),
                Column("n_steps", "INTEGER", False),
                Column("duration", "DOUBLE", False, "episode duration [s]"),
            ),
            ("episode_id",),
            "one row per raw experience",
        ),
        Table(
            "raw_steps",
            (
                *_CYCLE,
                Column("t", "DOUBLE", False, "time since the episode started [s]"),
                *(Column(n, "DOUBLE", False, f"{n} [{units[n]}]") for n in ir.raw_columns),
            ),
            (),  # unique by construction; an index here would slow bulk inserts fivefold
            "the percept and control signal vectors of each recorded cycle",
        ),
    ]
    for cls in ir.classes:
        for ab in cls.abstractions:
            out.append(
                Table(
                    cls.abstract_table(ab.name),
                    (
                        *_CYCLE,
                        *(
                            Column(e.name, "DOUBLE", False, f"{e.name} [{e.unit or '1'}]")
                            for e in ab.elements
                        ),
                    ),
                    (),
                    f"abstract experiences of {cls.name}, abstraction {ab.name}, computed "
                    "from the raw steps of its informative episodes",
                    abstract_view_sql(ir, cls, ab),
                )
            )
    return tuple(out)


def render_ddl(ir: ProjectIR, header: str) -> str:
    """The `schema.sql` text: CREATE TABLE IF NOT EXISTS statements with unit comments, then
    the macros and views that compute the abstract experiences."""
    parts = [header.replace("#", "--", 1), ""]
    views = [t for t in tables(ir) if not t.stored]
    for table in tables(ir):
        if table.stored:
            parts.append(create_table_sql(table))
            parts += _comments(table, "TABLE")
            parts.append("")
    if views:
        parts += [f"{m};" for m in macro_ddl()]
        parts.append("")
    for table in views:
        parts.append(create_view_sql(table) + ";")
        parts += _comments(table, "VIEW")
        parts.append("")
    return "\n".join(parts)


def create_table_sql(table: Table) -> str:
    """CREATE TABLE IF NOT EXISTS for a stored table."""
    cols = [f"    {_q(c.name)} {c.type}{'' if c.nullable else ' NOT NULL'}" for c in table.columns]
    if table.primary_key:
        cols.append(f"    PRIMARY KEY ({', '.join(_q(k) for k in table.primary_key)})")
    return f"CREATE TABLE IF NOT EXISTS {_q(table.name)} (\n" + ",\n".join(cols) + "\n);"


def create_view_sql(table: Table) -> str:
    """CREATE OR REPLACE VIEW for a computed table, its columns cast to their types."""
    assert table.view is not None
    return f"CREATE OR REPLACE VIEW {_q(table.name)} AS SELECT * FROM {table.source}"


def _comments(table: Table, kind: str) -> list[str]:
    out = [f"COMMENT ON {kind} {_q(table.name)} IS {_lit(table.comment)};"] if table.comment else []
    out += [
        f"COMMENT ON COLUMN {_q(table.name)}.{_q(c.name)} IS {_lit(c.comment)};"
        for c in table.columns
        if c.comment
    ]
    return out
