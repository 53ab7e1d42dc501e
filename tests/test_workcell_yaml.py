"""The located, safe YAML loader (phase 1): positions, refused tags, bombs, duplicates."""

from __future__ import annotations

import time

import pytest

from reachflow.workcell.errors import WorkcellInvalid
from reachflow.workcell.yaml_loader import MAX_NODES, Position, load_yaml_file, parse_yaml


def errors_of(text: str) -> list[str]:
    with pytest.raises(WorkcellInvalid) as caught:
        parse_yaml(text, "f.yaml")
    return [d.format() for d in caught.value.diagnostics]


def test_every_key_and_value_keeps_its_line_and_column() -> None:
    text = (
        "areas:\n"  # line 1
        "  N: {center: [0.3, 0, 0.8], radius: 0.08}\n"  # line 2
        "outputs:\n"  # line 3
        "  - type: event-log\n"  # line 4
        "    path: run.jsonl\n"  # line 5
    )
    loaded = parse_yaml(text, "f.yaml")
    where = loaded.locations
    assert where.key(("areas", "N")) == Position(2, 3)
    assert where.value(("areas", "N")) == Position(2, 6)
    # "  N: {center: [0.3, 0, 0.8], radius: 0.08}": '[' is column 15, the lone 0 is 21.
    assert where.value(("areas", "N", "center")) == Position(2, 15)
    assert where.value(("areas", "N", "center", 1)) == Position(2, 21)
    assert where.key(("areas", "N", "radius")) == Position(2, 30)
    assert where.value(("outputs", 0)) == Position(4, 5)
    assert where.key(("outputs", 0, "path")) == Position(5, 5)
    assert where.value(("outputs", 0, "path")) == Position(5, 11)


def test_a_missing_path_falls_back_to_its_nearest_ancestor() -> None:
    loaded = parse_yaml("a:\n  b: 1\n", "f.yaml")
    assert loaded.locations.value(("a", "b", "c", 3)) == Position(2, 6)
    assert loaded.locations.key(("a", "zz")) == Position(2, 3)


def test_plain_data_only_keys_are_strings_and_dates_stay_text() -> None:
    loaded = parse_yaml("on: yes\n1: 2024-05-01\nf: 1.5\nn: ~\ns: '010'\n", "f.yaml")
    # YAML 1.1 would make the key `on` True and the key 1 an int; a workcell's keys are names.
    assert loaded.data == {"on": True, "1": "2024-05-01", "f": 1.5, "n": None, "s": "010"}


def test_python_tags_are_refused_with_their_location() -> None:
    text = "a: 1\nb: !!python/object/apply:os.system ['echo hi']\nc: !!python/name:os.system\n"
    messages = errors_of(text)
    assert len(messages) == 2
    assert messages[0].startswith("f.yaml:2:4: b: the YAML tag '!!python/object/apply:os.system'")
    assert messages[1].startswith("f.yaml:3:4: c: the YAML tag '!!python/name:os.system'")
    assert all("not allowed" in m for m in messages)


@pytest.mark.parametrize("value", ["!custom 3", "!!binary aGk=", "!!set {a: null}"])
def test_any_non_plain_tag_is_refused(value: str) -> None:
    (message,) = errors_of(f"x: {value}\n")
    assert message.startswith("f.yaml:1:4: x: the YAML tag")


def test_alias_bomb_is_refused_quickly() -> None:
    # Nine levels of nine aliases: 9**9 (387 million) strings once expanded.
    lines = ['l0: &l0 ["lol"]']
    for level in range(1, 10):
        aliases = ", ".join([f"*l{level - 1}"] * 9)
        lines.append(f"l{level}: &l{level} [{aliases}]")
    text = "\n".join(lines) + "\n"
    started = time.perf_counter()
    (message,) = errors_of(text)
    assert time.perf_counter() - started < 1.0
    assert f"more than the limit of {MAX_NODES}" in message


def test_moderate_alias_reuse_is_fine() -> None:
    loaded = parse_yaml("d: &d {radius: 0.1}\na: *d\nb: *d\n", "f.yaml")
    assert loaded.data["a"] == loaded.data["b"] == {"radius": 0.1}
    assert loaded.data["a"] is not loaded.data["b"]  # built separately, never shared


def test_recursive_alias_is_refused() -> None:
    (message,) = errors_of("a: 1\nb: &loop\n  - *loop\n")
    assert message.startswith("f.yaml:2:4: ")
    assert "recursive anchor" in message


def test_duplicate_key_names_both_lines() -> None:
    messages = errors_of("areas:\n  N: {radius: 1}\n  M: {radius: 2}\n  N: {radius: 3}\n")
    assert messages == [
        "f.yaml:4:3: areas.N: duplicate key 'N' (lines 2 and 4); keep only one of them"
    ]


def test_merge_keys_fill_in_and_explicit_keys_win() -> None:
    text = "x: &base {radius: 0.08, height: 0.1}\nA: {<<: *base, radius: 0.05}\n"
    loaded = parse_yaml(text, "f.yaml")
    assert loaded.data["A"] == {"radius": 0.05, "height": 0.1}
    assert loaded.locations.value(("A", "radius")) == Position(2, 24)


def test_infinite_numbers_are_refused() -> None:
    (message,) = errors_of("radius: .inf\n")
    assert message.startswith("f.yaml:1:9: radius: .inf is not a finite number")


def test_syntax_error_is_located() -> None:
    (message,) = errors_of("a: [1, 2\nb: 3\n")
    assert message.startswith("f.yaml:2:")
    assert "YAML syntax error" in message


def test_tab_indentation_gets_a_hint() -> None:
    (message,) = errors_of("a:\n\tb: 1\n")
    assert message.startswith("f.yaml:2:1: YAML syntax error")
    assert "spaces, not tabs" in message


def test_two_documents_are_refused() -> None:
    (message,) = errors_of("a: 1\n---\nb: 2\n")
    assert message.startswith("f.yaml:2:1: the file holds more than one YAML document")


def test_an_empty_document_is_none() -> None:
    assert parse_yaml("# only a comment\n", "f.yaml").data is None


def test_missing_file(tmp_path) -> None:
    with pytest.raises(WorkcellInvalid) as caught:
        load_yaml_file(tmp_path / "nope.yaml", "nope.yaml")
    assert caught.value.diagnostics[0].format() == "nope.yaml:1:1: no such file; check the path"


def test_a_folder_is_not_a_file(tmp_path) -> None:
    with pytest.raises(WorkcellInvalid) as caught:
        load_yaml_file(tmp_path, "dir")
    assert "is a folder" in caught.value.diagnostics[0].message


def test_not_utf8_names_the_byte_position(tmp_path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: bench\nnote: caf\u00e9\n".encode("latin-1"))
    with pytest.raises(WorkcellInvalid) as caught:
        load_yaml_file(path, "latin1.yaml")
    # 'é' is byte 0xe9, the 10th character of line 2.
    assert caught.value.diagnostics[0].format() == (
        "latin1.yaml:2:10: the file is not UTF-8 text (byte 0xe9); save it as UTF-8"
    )


def test_a_utf8_byte_order_mark_is_accepted(tmp_path) -> None:
    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbfname: bench\n")
    assert load_yaml_file(path).data == {"name": "bench"}
