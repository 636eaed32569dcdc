"""The explanations of the codes of expressions (E101 and after)."""

# The examples and errors are verbatim lines of the corpus and of `rpllearn validate`.

from __future__ import annotations

from typing import Final

from rpllearn.explanations.base import Explanation

__all__ = ["EXPRESSION_EXPLANATIONS"]

#: In the order of :data:`rpllearn.diagnostics.CODES`.
EXPRESSION_EXPLANATIONS: Final[dict[str, Explanation]] = {
    "E101": Explanation(
        "E101",
        "Shorten the expression: move parts of it into features.",
        case="E101_expression_too_long",
        file="tasks.yaml",
        example="",
        error="error[E101]: expression is 2078 characters long, the limit is 2000",
    ),
    "E102": Explanation(
        "E102",
        "Split the expression into features, or remove needless brackets.",
        case="E102_expression_too_deep",
        file="tasks.yaml",
        example="failure:\n  - name: time_out\n"
        "    when: "
        "((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((x))))))))))))))))))))"
        ")))))))))))))))))))))))))))))))))))))))) < 6 m\n",
        error="error[E102]: brackets are nested more than 50 deep",
    ),
    "E103": Explanation(
        "E103",
        "Write the expression in the expression language's syntax (see docs/expressions.md).",
        case="E103_expression_syntax",
        file="tasks.yaml",
        example="failure:\n  - name: time_out\n    when: t - t_start > > 30 s\n",
        error="error[E103]: syntax error: invalid syntax",
    ),
    "E104": Explanation(
        "E104",
        "Use only the constructs of docs/expressions.md: no attributes, subscripts, lambdas or "
        "calls of anything but its functions.",
        case="E104_attribute_access",
        file="tasks.yaml",
        example="    when: t - t_start > 30 s\n  - name: out_of_bounds\n"
        "    when: abs(x.real) > 6 m or abs(y) > 4 m\n",
        error="error[E104]: attribute access is not allowed",
    ),
    "E105": Explanation(
        "E105",
        "Use one of the functions of docs/expressions.md; the message suggests the closest.",
        case="E105_unknown_function",
        file="tasks.yaml",
        example="success:\n  - name: reached\n    when: hypo(x - x_goal, y - y_goal) < 0.15 m\n",
        error="error[E105]: unknown function 'hypo'; did you mean 'hypot'?",
    ),
    "E106": Explanation(
        "E106",
        "Call the function with the number of arguments docs/expressions.md gives.",
        case="E106_wrong_arity",
        file="features.yaml",
        example="  - name: phi\n"
        "    description: bearing of the point reached, relative to the start heading\n"
        "    expr: angle_diff(atan2(y - initial(y)), initial(theta))\n",
        error="error[E106]: atan2() takes 2 arguments, got 1: atan2(y, x)",
    ),
    "E107": Explanation(
        "E107",
        "Use a name that is defined where the expression is: a state variable, a parameter, a "
        "feature, a goal parameter, `t` or `t_start` (the message lists them when few).",
        case="E107_unknown_name",
        file="features.yaml",
        example="  - name: elapsed\n    description: time taken to reach the point\n"
        "    expr: t - t_begin\n",
        error="error[E107]: unknown name 't_begin'",
    ),
    "E108": Explanation(
        "E108",
        "Compare and add only quantities of one dimension: fix the unit of the literal (`2 m`, "
        "not `2 deg`) or the name compared.",
        case="E108_incompatible_units",
        file="tasks.yaml",
        example="    when: t - t_start > 30 s\n  - name: out_of_bounds\n"
        "    when: x > 2 deg or abs(y) > 4 m\n",
        error="error[E108]: unit 'deg' (angle) is not compatible with 'm' (length) in 'x > 2 deg'",
    ),
    "E109": Explanation(
        "E109",
        "Write the literal's unit as pint spells it (`m`, `s`, `deg`, `m/s`); the message "
        "suggests the closest one.",
        case="E109_unknown_unit_literal",
        file="tasks.yaml",
        example="success:\n  - name: reached\n    when: hypot(x - x_goal, y - y_goal) < 0.15 mtr\n",
        error="error[E109]: unknown unit 'mtr'; did you mean 'meter'?",
    ),
    "E110": Explanation(
        "E110",
        "Give a condition (a comparison, `and`, `or`, `not`) where a condition is expected, and a "
        "quantity where a quantity is.",
        case="E110_condition_expected",
        file="tasks.yaml",
        example="failure:\n  - name: time_out\n    when: t - t_start\n",
        error="error[E110]: expected a condition, got a quantity (in s) in 't - t_start'",
    ),
    "E111": Explanation(
        "E111",
        "Use an integer exponent or a simple fraction of absolute value at most 8, and finite "
        "numbers.",
        case="E111_exponent_not_allowed",
        file="features.yaml",
        example="  - name: elapsed\n    description: time taken to reach the point\n"
        "    expr: (t - t_start) ** 20\n",
        error="error[E111]: exponent 20 is not allowed; use an integer or a simple fraction with "
        "absolute value at most 8",
    ),
    "E112": Explanation(
        "E112",
        "Use `final(x)` only in features, reflections and metrics; in conditions read the current "
        "value `x`.",
        case="E112_final_in_detect",
        file="experience.yaml",
        example="  parameters: [x_s, y_s, theta_s, theta_end]\n"
        "  start: hypot(x - x_s, y - y_s) < 0.05 m and abs(angle_diff(theta, theta_s)) < "
        "2 deg\n  end: angle_diff(final(theta), theta_end) >= 0 deg\n",
        error="error[E112]: final() is the value at the end of an episode: known in features, "
        "reflections and metrics, not here",
    ),
}
