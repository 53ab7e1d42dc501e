"""Friction a new user met at the command line, each tried as that user would."""

from __future__ import annotations

import pytest

from reachflow.cli import main
from reachflow.host import load_host
from reachflow.testing import write_bench_workcell
from reachflow.workcell.component_types import FIRST_PARTY_TYPES


def test_simulate_refuses_to_overwrite_without_force(tmp_path, capsys):
    bench = write_bench_workcell(tmp_path)
    out = tmp_path / "session.csv"
    out.write_text("my only recording\n")
    assert main(["simulate", str(bench), "--out", str(out), "--reaches", "3"]) == 2
    err = capsys.readouterr().err
    assert "the file exists; add --force" in err and err.count("\n") == 1
    assert out.read_text() == "my only recording\n"
    assert main(["simulate", str(bench), "--out", str(out), "--reaches", "3", "--force"]) == 0
    assert out.read_text().startswith("t,x,y,z")


def test_subcommand_help_has_a_description_and_the_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "Write a positions CSV of the built-in simulated operator" in text
    assert "(default: 60)" in text and "(default: 0)" in text
    with pytest.raises(SystemExit):
        main(["validate", "--help"])
    assert "Check workcell files without running them." in capsys.readouterr().out


def test_no_plugin_with_a_name_nothing_has_is_refused(capsys):
    assert main(["--no-plugin", "nosuch", "plugins"]) == 2
    err = capsys.readouterr().err
    assert "--no-plugin nosuch: no installed plugin has that name" in err
    assert "plot" in err  # it lists what could be meant
    assert main(["--no-plugin", "plot", "plugins"]) == 0


def test_the_install_hint_names_the_distribution_that_provides_the_type(tmp_path, capsys):
    bench = write_bench_workcell(tmp_path, outputs="  - {type: timeline-plot, path: t.png}\n")
    assert main(["--no-plugin", "plot", "validate", str(bench)]) == 2
    err = capsys.readouterr().err
    assert "pip install reachflow-plot)" in err
    assert "reachflow-timeline-plot" not in err


def test_the_first_party_type_table_matches_the_installed_plugins():
    host = load_host()
    actual = {}
    for kind, name in host.all_types():
        provider = host.provider(kind, name)
        if provider is not None and provider.distribution.startswith("reachflow-"):
            actual[name] = provider.distribution
    assert actual == FIRST_PARTY_TYPES


@pytest.mark.parametrize(
    ("text", "line", "hint"),
    [
        ("areas:\n  N: {center: [0.3, 0, 0.8], radius: 0.1, height: 0.1}\n"
         "   Q: {center: [0.3, 0, 0.8], radius: 0.1, height: 0.1}\n",
         5, "line 5 (3 spaces; line 4 has 2)"),
        ("areas:\n  N:\n    center: [0.3, 0, 0.8]\n      radius: 0.1\n",
         6, "line 6 (6 spaces; line 5 has 4)"),
    ],
)
def test_a_wrong_indent_gets_a_hint(tmp_path, capsys, text, line, hint):
    path = tmp_path / "indent.yaml"
    path.write_text("reachflow: 1\nsensor: {type: simulated-operator}\n" + text)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:{line}:")
    assert hint in err and "check the indentation" in err


def test_a_bad_utf8_byte_is_reported_on_its_own_line(tmp_path, capsys):
    bench = write_bench_workcell(tmp_path)
    csv = tmp_path / "session.csv"
    assert main(["simulate", str(bench), "--out", str(csv), "--reaches", "14"]) == 0
    lines = csv.read_bytes().split(b"\n")
    assert len(lines) > 600
    lines[500] = lines[500].replace(b",", b",\xff", 1)  # line 501 of the file
    csv.write_bytes(b"\n".join(lines))
    replay = write_bench_workcell(
        tmp_path, sensor=f"sensor: {{type: replay, positions: {csv.name}}}", name="r.yaml"
    )
    capsys.readouterr()
    assert main(["run", str(replay)]) == 1
    err = capsys.readouterr().err
    assert "session.csv:501: byte 0xff is not UTF-8 text; save the CSV as UTF-8" in err
    assert "this is a bug" not in err


def test_a_huge_name_is_refused_by_the_schema(tmp_path, capsys):
    bench = write_bench_workcell(tmp_path)
    bench.write_text(bench.read_text().replace("name: bench", "name: " + "n" * 900_000))
    assert main(["validate", str(bench)]) == 2
    err = capsys.readouterr().err
    assert f"{bench}:2:" in err and "name" in err
    assert len(err) < 400  # the 900 000 characters are not echoed back


def test_validate_warns_of_a_missing_session_and_run_says_how_to_make_it(tmp_path, capsys):
    replay = write_bench_workcell(
        tmp_path, sensor="sensor: {type: replay, positions: session.csv}", name="r.yaml"
    )
    assert main(["validate", str(replay)]) == 0
    captured = capsys.readouterr()
    assert f"{replay}:3:35: sensor.positions: warning: " in captured.err
    assert "reachflow simulate r.yaml --out session.csv" in captured.err
    assert main(["run", str(replay)]) == 1
    err = capsys.readouterr().err
    assert "does not exist" in err and "reachflow simulate" in err
    # simulate is the step that makes it: no warning about its own output
    assert main(["simulate", str(replay), "--out", str(tmp_path / "session.csv")]) == 0
    assert "warning" not in capsys.readouterr().err
    assert main(["validate", str(replay)]) == 0
    assert "warning" not in capsys.readouterr().err
