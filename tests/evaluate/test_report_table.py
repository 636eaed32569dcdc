"""The report's tables: what a cell says when a statistic covers fewer than all tasks."""

from __future__ import annotations

from typing import Any

from rpllearn.evaluate.report import EvalReport


def _summary(n: int, ratio_tasks: int) -> dict[str, Any]:
    return {
        "n": n,
        "successes": n,
        "success_rate": 1.0,
        "success_ci_lo": 0.9,
        "success_ci_hi": 1.0,
        "outcomes": {"succeeded": n},
        "time_mean": 2.0,
        "time_median": 2.0,
        "time_ratio_mean": 1.5,
        "time_ratio_median": 1.25,
        "time_ratio_tasks": ratio_tasks,
    }


def _report(**summaries: dict[str, Any]) -> EvalReport:
    return EvalReport("reach", 100, 0, [("time", "s")], summaries, [], ["time"])


def test_the_ratio_to_the_lower_bound_says_how_many_tasks_it_is_over() -> None:
    # 23 of 100 tasks had a bound of 0 (done at their start): the median is over the rest
    table = _report(learned=_summary(100, 77), chase=_summary(100, 100)).table()
    learned, chase = (
        line for line in table.splitlines() if line.startswith("| ") and "1.25" in line
    )
    assert learned.rstrip(" |").endswith("1.25 (77 of 100 tasks)")
    assert chase.rstrip(" |").endswith("1.25")


def test_a_report_without_the_count_reads_as_over_every_task() -> None:
    old = _summary(10, 10)
    del old["time_ratio_tasks"]  # a report.json written before the count was kept
    assert _report(learned=old).table().splitlines()[-1].rstrip(" |").endswith("1.25")
