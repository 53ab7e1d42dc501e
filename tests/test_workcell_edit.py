"""Numbers changed in place: everything around them stays byte for byte."""

from __future__ import annotations

import pytest

from reachflow.workcell.edit import YamlEditError, replace_numbers

TEXT = (
    "areas:   # measured 2026-12\r\n"
    "  N:  {center: [0.30,  0.00, 0.80], radius: 0.08}\r\n"
    "  Q1:\r\n"
    "    center:\r\n"
    "      - 0.8    # x\r\n"
    "      - -0.4\r\n"
    "      - 0.8\r\n"
)


def test_flow_and_block_lists_change_only_their_numbers() -> None:
    after = replace_numbers(
        TEXT,
        "cell.yaml",
        {("areas", "N", "center"): ["0.312", "0.004", "0.801"],
         ("areas", "Q1", "center"): ["0.79", "-0.41", "0.8"]},
    )
    assert after == (
        "areas:   # measured 2026-12\r\n"
        "  N:  {center: [0.312,  0.004, 0.801], radius: 0.08}\r\n"
        "  Q1:\r\n"
        "    center:\r\n"
        "      - 0.79    # x\r\n"
        "      - -0.41\r\n"
        "      - 0.8\r\n"
    )


@pytest.mark.parametrize(
    ("text", "path", "message"),
    [
        ("a: &p [1, 2]\nb: *p\n", ("a",), r"cell.yaml:1: a: is written through an anchor"),
        ("x: &m {c: [1, 2]}\nb: {<<: *m}\n", ("b", "c"),
         r"cell.yaml:2: b.c: comes from a merged anchor"),
        ("b: {d: [1, 2]}\n", ("b", "c"), r"cell.yaml:1: b.c: is missing; write c: \[...\] in b"),
        ("b: {c: [1, 2, 3]}\n", ("b", "c"), r"b.c: expected a list of 2 plain numbers"),
        ("b: {c: ['1', 2]}\n", ("b", "c"), r"b.c: expected a list of 2 plain numbers"),
        ("b: {c: [1, 2\n", ("b", "c"), r"cell.yaml: not readable YAML"),
    ],
)
def test_what_cannot_be_changed_on_its_own_is_refused(
    text: str, path: tuple[str, ...], message: str
) -> None:
    with pytest.raises(YamlEditError, match=message):
        replace_numbers(text, "cell.yaml", {path: ["7", "8"]})
