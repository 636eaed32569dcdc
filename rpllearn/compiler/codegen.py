"""Render the generated plan package of a project from its IR.

Stages: `render` (one Jinja template per file over the IR) -> `format_python` (ruff
format) -> `write_package` (atomically, all files or none). Every generated line comes
from a template in `rpllearn/compiler/templates`; the filters here only turn values into
literals (`pyfloat`, `pylist`, `pytuple`, `pyrepr`), order names (`all_order`), drop
redundant parentheses of a lowered expression (`bare`), and wrap the prose the formatter
leaves alone (`docstring`, `comment`, `with_comment`).

Layout is the formatter's: the rendered Python text is passed through `ruff format
--isolated` (ruff's defaults, no configuration file read) with the ruff of this
environment, so every file passes `ruff format --check --isolated` and a long expression
(a condition lowered to numpy may be hundreds of characters) is broken as the formatter
breaks it. Running the formatter, rather than writing formatted text by hand, keeps one
layout rule for all generated code. The output depends only on the IR and the ruff
version: no timestamps, no hash-ordered iteration, so the same specs give byte-identical
files with the same ruff, in any process and on any machine.
"""

from __future__ import annotations

import functools
import importlib
import os
import re
import shutil
import subprocess
import tempfile
import textwrap
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import jinja2

from rpllearn import __version__
from rpllearn.compiler.ddl import render_ddl
from rpllearn.compiler.ir import ExperienceClassIR, PlanIR, ProjectIR
from rpllearn.compiler.plan_package import MODULES, experience_module
from rpllearn.errors import CompileError
from rpllearn.logio import lisp_key

__all__ = [
    "LINE_LENGTH",
    "PlanFunction",
    "PlanStep",
    "format_python",
    "header",
    "plan_steps",
    "python_header",
    "render",
    "template_environment",
    "write_package",
]

#: The line length of `ruff format --isolated` (ruff's default), which prose is wrapped to.
LINE_LENGTH = 88


def _camel(name: str) -> str:
    return "".join(part[:1].upper() + part[1:] for part in name.split("_"))


def _pyfloat(value: float) -> str:
    """A float literal that reads back as exactly `value` (`repr` round-trips)."""
    text = repr(float(value))
    if text in ("inf", "-inf", "nan"):
        raise CompileError(f"non-finite constant {text} in generated code")
    return text


def _pylist(values: list[float] | tuple[float, ...]) -> str:
    """A list literal of floats."""
    return "[" + ", ".join(_pyfloat(v) for v in values) + "]"


def _pytuple(items: list[str] | tuple[str, ...]) -> str:
    """A tuple literal of strings, a one-tuple with its comma."""
    inner = ", ".join(f'"{i}"' for i in items)
    return f"({inner},)" if len(items) == 1 else f"({inner})"


def _g12(value: float) -> str:
    """A number for a comment, without the float noise of a unit conversion."""
    return f"{value:.12g}"


def _all_order(names: list[str]) -> list[str]:
    """`__all__` names in the order ruff's RUF022 wants: constants, classes, functions."""

    def key(name: str) -> tuple[int, str]:
        kind = 0 if name.isupper() else 1 if name[:1].isupper() else 2
        return (kind, name)

    return sorted(names, key=key)


def _matching(source: str, open_at: int) -> int:
    depth = 0
    for i in range(open_at, len(source)):
        depth += {"(": 1, ")": -1}.get(source[i], 0)
        if depth == 0:
            return i
    raise CompileError(f"unbalanced parentheses in generated expression {source!r}")


def _bare(source: str) -> str:
    """Drop parentheses a person would not write, which the formatter keeps: around the
    whole expression (it becomes an argument) and around the sole argument of a call,
    `f((a - b))`."""
    i = source.find("((")
    while i != -1:
        inner_close = _matching(source, i + 1)
        called = i > 0 and (source[i - 1].isalnum() or source[i - 1] == "_")
        if called and inner_close + 1 < len(source) and source[inner_close + 1] == ")":
            source = source[: i + 1] + source[i + 2 : inner_close] + source[inner_close + 1 :]
        i = source.find("((", i + 1)
    if source.startswith("(") and _matching(source, 0) == len(source) - 1:
        source = source[1:-1]
    return source


def _wrap(text: str, width: int, first: str = "", rest: str = "") -> list[str]:
    """`text` reflowed into lines of at most `width` (a longer word keeps its own line)."""
    return textwrap.wrap(
        " ".join(text.split()),
        width,
        initial_indent=first,
        subsequent_indent=rest,
        break_long_words=False,
        break_on_hyphens=False,
    ) or [first.rstrip()]


def _docstring(text: str, indent: int = 4) -> str:
    """`text` as a docstring at `indent` spaces, its paragraphs (split at blank lines)
    reflowed to the line length; a paragraph whose lines are indented (a literal block) is
    kept line by line. The formatter never breaks a string, so this is where prose is laid
    out."""
    pad = " " * indent
    text = textwrap.dedent(text).strip("\n").replace("\\", "\\\\").replace('"', '\\"')
    paragraphs = re.split(r"\n[ \t]*\n", text)
    one_line = " ".join(paragraphs[0].split())
    if len(paragraphs) == 1 and indent + len(one_line) + 6 <= LINE_LENGTH:
        return f'"""{one_line}"""'
    lines: list[str] = []
    for i, paragraph in enumerate(paragraphs):
        if i:
            lines.append("")
        if paragraph.startswith((" ", "\t")):
            lines.extend(line.rstrip() for line in paragraph.splitlines())
        else:
            lines.extend(_wrap(paragraph, LINE_LENGTH - indent, '"""' if i == 0 else ""))
    if paragraphs[0].startswith((" ", "\t")):
        lines[0] = '"""' + lines[0].lstrip()
    body = "".join(f"\n{pad}{line}" if line else "\n" for line in lines[1:])
    return f'{lines[0]}{body}\n{pad}"""'


def _comment(text: str, indent: int = 0) -> str:
    """`text` as `#` comment lines at `indent` spaces, reflowed to the line length."""
    pad = " " * indent
    return f"\n{pad}".join(_wrap(text, LINE_LENGTH - indent, "# ", "# "))


def _with_comment(code: str, note: str, indent: int = 4) -> str:
    """A line of `code` with `note` as its trailing comment, or the comment on the lines
    above it where that line would be too long."""
    line = f"{code}  # {' '.join(note.split())}"
    if indent + len(line) <= LINE_LENGTH:
        return line
    return f"{_comment(note, indent)}\n{' ' * indent}{code}"


def header(ir: ProjectIR) -> str:
    """The one-line header of a generated file other than Python (`schema.sql`)."""
    files = ", ".join(ir.files)
    return f"# generated by rpllearn {__version__} from {files} (sha256:{ir.sha256}). Do not edit."


def python_header(ir: ProjectIR, routine: str | None = None) -> str:
    """The comment lines a generated Python file starts with: the specs' digest (first line),
    then the version and the spec files; `routine` names the learning problem of a learned
    routine. The first line holds the full digest, so it is the one line that may exceed the
    line length (by at most 11 characters)."""
    files = ", ".join(ir.files)
    if routine is None:
        first = f"# generated (sha256:{ir.sha256}). Do not edit."
        rest = f"Plan package by rpllearn {__version__} from the specs of that digest: {files}."
    else:
        first = f"# generated by rpllearn (sha256:{ir.sha256})"
        rest = (
            f"Routine learned by '{routine}', by rpllearn {__version__} from the specs of that "
            f"digest: {files}. Do not edit."
        )
    return first + "\n" + _comment(rest)


@dataclass(frozen=True)
class PlanFunction:
    """A function of the collect plan: a binding of the parameters (or a wait's duration),
    or, with `until`, a condition of the state, the parameters and the time."""

    fn: str
    source: str
    python: str
    until: bool = False


@dataclass(frozen=True)
class PlanStep:
    """A plan node as the template writes it: IR values, and the names of its functions."""

    op: str
    children: tuple[PlanStep, ...]
    bindings: tuple[tuple[str, str], ...]  # (variable, function)
    duration: str | None
    until: str | None
    via: str
    tolerance: float


def plan_steps(node: PlanIR, functions: list[PlanFunction]) -> PlanStep:
    """The `PlanStep` tree of a plan; the functions it refers to are appended to
    `functions` in plan order, numbered by that order (`_plan_<k>_...`)."""

    def add(suffix: str, source: str, python: str, until: bool = False) -> str:
        fn = f"_plan_{len(functions)}_{suffix}"
        functions.append(PlanFunction(fn, source, python, until))
        return fn

    children = tuple(plan_steps(c, functions) for c in node.children)
    until = duration = None
    if node.until is not None:
        until = add("until", node.until.source, node.until.python, until=True)
    if node.op == "wait" and node.duration is not None:
        duration = add("wait", node.duration.source, node.duration.python)
    bindings = tuple(
        (var, add(f"{node.op}_{var}", expr.source, expr.python)) for var, expr in node.bindings
    )
    return PlanStep(node.op, children, bindings, duration, until, node.via, node.tolerance_si)


@functools.cache
def template_environment(package: str) -> jinja2.Environment:
    """The Jinja environment of the templates in `package`'s `templates` directory, with
    the filters above. Undefined names fail; nothing is escaped (the output is Python).
    One per package, so each template is compiled once."""
    env = jinja2.Environment(
        loader=jinja2.PackageLoader(package, "templates"),
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
        autoescape=False,
    )
    env.filters.update(
        camel=_camel,
        lispkey=lisp_key,
        pyfloat=_pyfloat,
        pylist=_pylist,
        pytuple=_pytuple,
        pyrepr=repr,
        g12=_g12,
        all_order=_all_order,
        bare=_bare,
        docstring=_docstring,
        comment=_comment,
        with_comment=_with_comment,
    )
    return env


def _ruff() -> str:
    """The ruff executable of this environment (not one found on `PATH`, which may be
    another version and lay the code out otherwise)."""
    try:
        found: str = importlib.import_module("ruff").find_ruff_bin()
    except (ImportError, FileNotFoundError) as exc:
        raise CompileError(
            "formatting the generated code needs ruff installed in this Python environment "
            f"(pip install ruff): {exc}"
        ) from None
    return found


@functools.lru_cache(maxsize=64)
def _formatted(items: tuple[tuple[str, str], ...]) -> tuple[str, ...]:
    with tempfile.TemporaryDirectory(prefix="rpllearn-format-") as tmp:
        paths = [Path(tmp) / name for name, _ in items]
        for path, (_, text) in zip(paths, items, strict=True):
            path.write_text(text, encoding="utf-8")
        proc = subprocess.run(
            [_ruff(), "format", "--isolated", "--no-cache", *map(str, paths)],
            capture_output=True,
            text=True,
            check=False,
        )
        if proc.returncode != 0:
            report = (proc.stderr or proc.stdout).replace(tmp + os.sep, "")
            raise CompileError(f"ruff format rejected the generated code:\n{report.strip()}")
        return tuple(path.read_text(encoding="utf-8") for path in paths)


def format_python(files: Mapping[str, str]) -> dict[str, str]:
    """File name -> text of Python files, as `ruff format --isolated` writes them.

    One ruff run formats all of them; the result is cached for the same input.
    """
    items = tuple(sorted(files.items()))
    return dict(zip((name for name, _ in items), _formatted(items), strict=True))


_TEMPLATES = {"__init__": "init", **{m: m for m in MODULES}}


def render(ir: ProjectIR) -> dict[str, str]:
    """Relative file name -> text of every generated file."""
    env = template_environment("rpllearn.compiler")
    ctx = {"ir": ir, "header": python_header(ir), "version": __version__}
    python = {
        f"{module}.py": env.get_template(f"{template}.py.j2").render(ctx)
        for module, template in _TEMPLATES.items()
    }
    for cls in ir.classes:
        python[f"{experience_module(cls.name)}.py"] = _render_class(env, ir, cls, ctx)
    files = format_python(python)
    files["schema.sql"] = render_ddl(ir, header(ir))
    files["py.typed"] = ""
    return dict(sorted(files.items()))


def _render_class(
    env: jinja2.Environment, ir: ProjectIR, cls: ExperienceClassIR, ctx: dict[str, object]
) -> str:
    params = next((d.parameters for d in ir.distributions if d.of == cls.parameters), ())
    if not params:
        raise CompileError(f"experience class '{cls.name}' has no distribution of its parameters")
    functions: list[PlanFunction] = []
    plan = plan_steps(cls.plan, functions)
    return env.get_template("experience.py.j2").render(
        ctx, c=cls, params=params, plan=plan, functions=functions
    )


def write_package(files: dict[str, str], out: Path) -> None:
    """Write all files into `out` atomically: a failure leaves the old package untouched.

    The files are written to a temporary sibling directory, which then replaces `out` by two
    renames; if the second fails, the old package is moved back.
    """
    out = out.resolve()
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as exc:
        raise CompileError(f"cannot write the plan package to {out}: {exc}") from exc
    old: Path | None = None
    try:
        tmp.chmod(0o755)  # mkdtemp makes it private; a package directory is not
        for name, text in files.items():
            (tmp / name).write_text(text, encoding="utf-8")
        if out.exists():
            old = out.with_name(f".{out.name}.old.{os.getpid()}")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(out, old)
        try:
            os.replace(tmp, out)
        except BaseException:
            if old is not None:
                os.replace(old, out)
                old = None
            raise
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError):
            raise CompileError(f"cannot write the plan package to {out}: {exc}") from exc
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
