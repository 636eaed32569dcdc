"""Parsing: expression text to an :data:`~rpllearn.spec.expr.tree.Expr` tree.

Python's :mod:`ast` parses the text (with quantity literals replaced by placeholders, see
:mod:`rpllearn.spec.expr.scan`) and the tree is converted against an allow-list; anything
else is rejected with a located error.
"""

from __future__ import annotations

import ast
import bisect
import difflib
import math
import re
import warnings
from collections.abc import Mapping, Sequence
from typing import Any, Final

from rpllearn.errors import ExprError
from rpllearn.spec.expr import tree
from rpllearn.spec.expr.functions import EPISODE_FUNCTIONS, FUNCTIONS, check_arity
from rpllearn.spec.expr.limits import MAX_DEPTH, MAX_NODES
from rpllearn.spec.expr.scan import QuantityLiteral, find_literals, prescan
from rpllearn.spec.units import parse_unit, si_factor

__all__ = ["parse_expr"]


_BINOPS: Final[Mapping[type[ast.operator], str]] = {
    ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**",
}  # fmt: skip
_FORBIDDEN_BINOPS: Final[Mapping[type[ast.operator], str]] = {
    ast.Mod: "%", ast.FloorDiv: "//", ast.MatMult: "@", ast.LShift: "<<", ast.RShift: ">>",
    ast.BitAnd: "&", ast.BitOr: "|", ast.BitXor: "^",
}  # fmt: skip
_CMPOPS: Final[Mapping[type[ast.cmpop], str]] = {
    ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!=",
}  # fmt: skip
_FORBIDDEN_CMPOPS: Final[Mapping[type[ast.cmpop], str]] = {
    ast.Is: r"is", ast.IsNot: r"is\s+not", ast.In: r"in", ast.NotIn: r"not\s+in",
}  # fmt: skip
_FORBIDDEN_NODES: Final[Mapping[type[ast.AST], str]] = {
    ast.Attribute: "attribute access is not allowed",
    ast.Subscript: "subscripts are not allowed",
    ast.Lambda: "lambda is not allowed",
    ast.ListComp: "comprehensions are not allowed",
    ast.SetComp: "comprehensions are not allowed",
    ast.DictComp: "comprehensions are not allowed",
    ast.GeneratorExp: "comprehensions are not allowed",
    ast.JoinedStr: "strings are not allowed",
    ast.List: "list literals are not allowed",
    ast.Tuple: "tuples are not allowed",
    ast.Dict: "dict literals are not allowed",
    ast.Set: "set literals are not allowed",
    ast.Starred: "starred expressions are not allowed",
    ast.NamedExpr: "assignment expressions (:=) are not allowed",
    ast.Await: "await is not allowed",
    ast.Yield: "yield is not allowed",
    ast.YieldFrom: "yield is not allowed",
    ast.Slice: "slices are not allowed",
}
# Nodes that are not counted towards MAX_NODES: operator and context markers.
_MARKERS: Final = (ast.expr_context, ast.operator, ast.unaryop, ast.cmpop, ast.boolop)


class _Converter:
    """Turns a Python ``ast`` tree into :data:`Expr`, mapping offsets to the original text."""

    def __init__(self, source: str, processed: str, literals: Sequence[QuantityLiteral]) -> None:
        self.source = source
        self.processed = processed
        self.literals = {lit.offset: lit for lit in literals}
        # ast column offsets count UTF-8 bytes; error offsets count characters.
        self.byte_starts: list[int] | None = None
        if not processed.isascii():
            starts = [0]
            for ch in processed:
                starts.append(starts[-1] + len(ch.encode("utf-8")))
            self.byte_starts = starts

    def char(self, byte_offset: int | None) -> int:
        if byte_offset is None:
            return 0
        if self.byte_starts is None:
            return byte_offset
        return bisect.bisect_left(self.byte_starts, byte_offset)

    def span(self, node: ast.AST) -> tuple[int, int]:
        start = self.char(getattr(node, "col_offset", 0))
        end = self.char(getattr(node, "end_col_offset", None) or 0)
        return start, max(1, end - start)

    def loc(self, node: ast.AST) -> dict[str, Any]:
        start, length = self.span(node)
        return {"offset": start, "length": length, "text": self.source[start : start + length]}

    def fail(self, code: str, message: str, node: ast.AST) -> ExprError:
        start, length = self.span(node)
        return ExprError(code, message, start, length)

    def between(self, left: ast.AST, right: ast.AST, pattern: str) -> tuple[int, int]:
        """Locate an operator token between two operands (the ast does not record it)."""
        start = self.span(left)[0] + self.span(left)[1]
        end = self.span(right)[0]
        match = re.search(pattern, self.processed[start:end])
        if match is None:  # pragma: no cover - the operator is always between its operands
            return start, max(1, end - start)
        return start + match.start(), max(1, match.end() - match.start())

    def limits(self, root: ast.AST) -> None:
        """Enforce MAX_NODES and MAX_DEPTH without recursion (the tree may be deep)."""
        count = 0
        stack: list[tuple[ast.AST, int]] = [(root, 0)]
        while stack:
            node, depth = stack.pop()
            if isinstance(node, _MARKERS):
                continue
            count += 1
            if count > MAX_NODES:
                raise ExprError(
                    "E102",
                    f"expression has more than {MAX_NODES} parts",
                    0,
                    max(1, len(self.source)),
                )
            if depth > MAX_DEPTH:
                raise self.fail(
                    "E102", f"expression is nested more than {MAX_DEPTH} levels deep", node
                )
            stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))

    def convert(self, node: ast.expr) -> tree.Expr:
        if isinstance(node, ast.Constant):
            return self.constant(node)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.Not):
                return tree.Not(self.convert(node.operand), **self.loc(node))
            if isinstance(node.op, ast.Invert):
                raise ExprError("E104", "operator '~' is not allowed", self.span(node)[0], 1)
            op = "-" if isinstance(node.op, ast.USub) else "+"
            return tree.Unary(op, self.convert(node.operand), **self.loc(node))
        if isinstance(node, ast.BinOp):
            return self.binop(node)
        if isinstance(node, ast.BoolOp):
            op = "and" if isinstance(node.op, ast.And) else "or"
            values = tuple(self.convert(v) for v in node.values)
            return tree.BoolOp(op, values, **self.loc(node))
        if isinstance(node, ast.Compare):
            return self.compare(node)
        if isinstance(node, ast.Call):
            return self.call(node)
        if isinstance(node, ast.IfExp):
            return tree.IfExp(
                test=self.convert(node.test),
                body=self.convert(node.body),
                orelse=self.convert(node.orelse),
                **self.loc(node),
            )
        raise self.forbidden(node)

    def forbidden(self, node: ast.expr) -> ExprError:
        message = _FORBIDDEN_NODES.get(type(node), f"'{type(node).__name__}' is not allowed")
        if isinstance(node, ast.Attribute | ast.Subscript):
            # Point at ``.attr`` or ``[index]``, after the value.
            value_start, value_length = self.span(node.value)
            start, length = self.span(node)
            after = value_start + value_length
            return ExprError("E104", message, after, start + length - after)
        return self.fail("E104", message, node)

    def constant(self, node: ast.Constant) -> tree.Num:
        value = node.value
        if isinstance(value, str | bytes):
            raise self.fail("E104", "strings are not allowed", node)
        if isinstance(value, complex):
            raise self.fail("E104", "complex numbers are not allowed", node)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail("E104", f"the constant {value!r} is not allowed", node)
        return self.number(value, None, node)

    def number(self, value: float | int, unit: str | None, node: ast.AST) -> tree.Num:
        try:
            magnitude = float(value)
        except OverflowError:
            magnitude = math.inf
        if not math.isfinite(magnitude):
            raise self.fail("E111", "number is out of range", node)
        return tree.Num(magnitude, unit, **self.loc(node))

    def name(self, node: ast.Name) -> tree.Expr:
        start = self.span(node)[0]
        if node.id.startswith("_"):
            lit = self.literals.get(start)
            if lit is not None and node.id == "_" * lit.length:
                return self.literal(lit, node)
            raise self.fail("E104", f"names starting with '_' are not allowed: '{node.id}'", node)
        return tree.Name(node.id, **self.loc(node))

    def literal(self, lit: QuantityLiteral, node: ast.Name) -> tree.Num:
        try:
            unit = parse_unit(lit.unit)
        except ExprError as exc:
            raise ExprError("E109", exc.message, lit.unit_offset, len(lit.unit)) from None
        try:
            value = float(lit.number)
        except ValueError:
            raise ExprError(
                "E103", f"invalid number '{lit.number}'", lit.offset, len(lit.number)
            ) from None
        num = self.number(value, lit.unit, node)
        if not math.isfinite(num.value * si_factor(unit)):
            raise self.fail("E111", "quantity is out of range once converted to SI", node)
        return num

    def binop(self, node: ast.BinOp) -> tree.Expr:
        op_type = type(node.op)
        if op_type in _FORBIDDEN_BINOPS:
            symbol = _FORBIDDEN_BINOPS[op_type]
            start, length = self.between(node.left, node.right, re.escape(symbol))
            raise ExprError("E104", f"operator '{symbol}' is not allowed", start, length)
        left = self.convert(node.left)
        right = self.convert(node.right)
        return tree.Binary(_BINOPS[op_type], left, right, **self.loc(node))

    def compare(self, node: ast.Compare) -> tree.Compare:
        operands = [node.left, *node.comparators]
        ops: list[str] = []
        for i, op in enumerate(node.ops):
            if type(op) in _FORBIDDEN_CMPOPS:
                pattern = _FORBIDDEN_CMPOPS[type(op)]
                start, length = self.between(operands[i], operands[i + 1], rf"\b{pattern}\b")
                word = re.sub(r"\\s\+", " ", pattern)
                raise ExprError("E104", f"operator '{word}' is not allowed", start, length)
            ops.append(_CMPOPS[type(op)])
        converted = tuple(self.convert(o) for o in operands)
        return tree.Compare(tuple(ops), converted, **self.loc(node))

    def call(self, node: ast.Call) -> tree.Call:
        if not isinstance(node.func, ast.Name):
            if isinstance(node.func, ast.Attribute | ast.Subscript):
                raise self.forbidden(node.func)
            raise self.fail("E104", "only functions from the function table can be called", node)
        name = node.func.id
        if name.startswith("_"):
            raise self.fail("E104", f"names starting with '_' are not allowed: '{name}'", node.func)
        fdef = FUNCTIONS.get(name)
        if fdef is None:
            close = difflib.get_close_matches(name, list(FUNCTIONS), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise self.fail("E105", f"unknown function '{name}'{hint}", node.func)
        if node.keywords:
            raise self.fail("E104", "keyword arguments are not allowed", node.keywords[0])
        for arg in node.args:
            if isinstance(arg, ast.Starred):
                raise self.fail("E104", "starred arguments are not allowed", arg)
        check_arity(fdef, self.span(node), [self.span(a) for a in node.args])
        if name in EPISODE_FUNCTIONS and not isinstance(node.args[0], ast.Name):
            raise self.fail(
                "E104", f"the argument of {name}() must be a name, e.g. {name}(x)", node.args[0]
            )
        args = tuple(self.convert(a) for a in node.args)
        return tree.Call(name, args, **self.loc(node))


def parse_expr(source: str) -> tree.Expr:
    """Parse an expression string into an :data:`Expr` tree, or raise :class:`ExprError`.

    Only syntax, allowed constructs, known functions and their arities, number ranges and the
    units of quantity literals are checked here; names and dimensions need an environment and
    are checked by :func:`check_expr`.
    """
    if not isinstance(source, str):
        raise ExprError("E103", f"an expression must be a string, not {type(source).__name__}")
    text = prescan(source)
    literals = find_literals(text)
    # Each literal becomes a name made of underscores, exactly as long as the literal. Users
    # cannot write names starting with '_', so the placeholder is unambiguous, and because no
    # character moves, every offset Python reports is already an offset into ``source``:
    # the offset map is the identity.
    processed = list(text)
    for lit in literals:
        processed[lit.offset : lit.offset + lit.length] = "_" * lit.length
    ptext = "".join(processed)
    try:
        with warnings.catch_warnings():
            # e.g. "'is' with a literal"; such constructs are rejected below anyway.
            warnings.simplefilter("ignore")
            parsed = ast.parse(ptext, mode="eval")
    except SyntaxError as exc:
        raise _syntax_error(exc, source) from None
    except (RecursionError, MemoryError):
        raise ExprError("E102", "expression is too complex to parse", 0, len(source)) from None
    except ValueError as exc:
        raise ExprError("E103", f"invalid expression: {exc}", 0, len(source)) from None
    converter = _Converter(source, ptext, literals)
    converter.limits(parsed.body)
    return converter.convert(parsed.body)


def _syntax_error(exc: SyntaxError, source: str) -> ExprError:
    # SyntaxError offsets are 1-based characters; 0 or None mean "at the end of the input".
    offset = (exc.offset or 0) - 1
    if offset < 0 or (exc.lineno or 1) > 1:
        offset = len(source.rstrip())
    offset = min(offset, len(source))
    end = exc.end_offset or 0
    length = end - 1 - offset if (exc.end_lineno or 1) == (exc.lineno or 1) else 1
    message = exc.msg or "invalid syntax"
    inch = _INCH_AFTER_NUMBER.search(source)
    if inch is not None:  # `16 in` reads as the keyword `in`, not as a unit
        message += "; 'in' is a keyword in an expression: write the unit as 'inch'"
        offset, length = inch.start(1), 2
    return ExprError("E103", f"syntax error: {message}", offset, max(1, length))


_INCH_AFTER_NUMBER = re.compile(r"(?<![\w.])\d[\d.eE+-]*\s*(in)\b")
