"""``reachflow eval`` lists the late, wrong and false-stop reaches with their times, so
that a user can jump to that moment of a saved session (``reachflow view``)."""

from __future__ import annotations

from typing import Any

from reachflow.compare import BAD_CALLS_SHOWN, bad_calls, format_evaluation


def reach(verdict: str, t_leave: float, t_enter: float, *, origin: str = "N",
          target: str = "Q1", wrong: bool = False, predicted: list[Any] | None = None
          ) -> dict[str, Any]:
    return {"origin": origin, "target": target, "t_leave": t_leave, "t_enter": t_enter,
            "verdict": verdict, "wrong": wrong, "predicted": predicted or []}


def test_only_bad_calls_are_listed_with_their_window() -> None:
    figures = {"records": [
        reach("demonstration", 1.0, 1.5),
        reach("in_time", 3.0, 3.6, predicted=["Q1"]),
        reach("late", 5.25, 5.9, predicted=[None, "Q2", "Q2", None]),
        reach("in_time", 7.0, 7.5, wrong=True, predicted=["Q2", "Q1"]),
        reach("false_stop", 9.0, 9.4, origin="Q1", target="N", predicted=["Q2"]),
        reach("ok", 11.0, 11.4, origin="Q1", target="N"),
    ]}
    lines = bad_calls(figures)
    assert len(lines) == 3
    assert lines[0].split()[:2] == ["late", "N"] and "t 5.25-5.90 s" in lines[0]
    assert lines[0].endswith("predicted: Q2")  # repeats and withdrawals left out
    assert lines[1].split()[0] == "wrong" and "t 7.00-7.50 s" in lines[1]
    assert lines[2].split()[:2] == ["false", "stop"] and "Q1 -> N" in lines[2]


def test_the_text_report_lists_them_under_the_table_and_caps_the_list() -> None:
    many = [reach("late", float(i), i + 0.5) for i in range(BAD_CALLS_SHOWN + 3)]
    report = {"workcell": "bench", "methods": {
        "fused": {"critical_reaches": 3, "records": [reach("in_time", 1.0, 2.0)]},
        "thesis": {"critical_reaches": 3, "records": many},
    }}
    text = format_evaluation(report)
    assert "fused:" not in text  # nothing bad: no list
    assert f"thesis: {len(many)} late, wrong or false-stop reaches" in text
    assert text.count("\n  late ") == BAD_CALLS_SHOWN
    assert "... 3 more" in text
