"""The ``reachflow`` command line. ``python -m reachflow`` is the same program.

User mistakes end with a one-line message and exit status 2 (validation) or 1 (a run
that could not proceed); ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from reachflow import __version__, hookimpl
from reachflow.host import PluginHost, load_host, plugin_names
from reachflow.teach_base import add_parser as add_teach_base
from reachflow.teach_frame import add_parser as add_teach_frame

if TYPE_CHECKING:
    from reachflow.workcell.model import Workcell

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_INVALID = 2


class _HelpFormatter(argparse.HelpFormatter):
    """Adds ``(default: X)`` to an option's help when it has a real default the help text
    does not already mention (argparse's own formatter also prints None and False)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            action.option_strings
            and default is not None
            and default is not False
            and default != []
            and default is not argparse.SUPPRESS
            and "default" not in text
        ):
            text += " (default: %(default)s)"
        return text


class CliError(Exception):
    """A user-facing failure: printed as one line, exit status ``code``."""

    def __init__(self, message: str, code: int = EXIT_FAILED) -> None:
        super().__init__(message)
        self.code = code


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    pre = _pre_parser().parse_known_args(argv)[0]
    unknown = sorted(set(pre.no_plugin) - set(plugin_names()))
    if unknown:
        print(
            f"reachflow: error: --no-plugin {unknown[0]}: no installed plugin has that name; "
            f"installed: {', '.join(plugin_names())} (`reachflow plugins` lists them)",
            file=sys.stderr,
        )
        return EXIT_INVALID
    host = load_host(blocked=pre.no_plugin)
    parser = build_parser(host)
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return EXIT_INVALID
    args.host = host
    try:
        if args.strict_plugins and host.load_errors():
            names = ", ".join(sorted(host.load_errors()))
            raise CliError(f"plugins failed to load (--strict-plugins): {names}", EXIT_FAILED)
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("reachflow: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # `reachflow plugins --json | head`: the reader left; nothing more to say.
        with contextlib.suppress(OSError):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the flush at exit
        return EXIT_OK
    except Exception as exc:
        if args.debug:
            raise
        code, message = _describe_failure(exc)
        print(f"reachflow: error: {message}", file=sys.stderr)
        return code


def _describe_failure(exc: Exception) -> tuple[int, str]:
    from reachflow.components import ComponentError
    from reachflow.prediction import LibraryError
    from reachflow.prediction.options import PredictionOptionsError
    from reachflow.run import RunError
    from reachflow.sensing import SensingError
    from reachflow.teach_areas import TeachAreasError
    from reachflow.workcell import WorkcellInvalid

    if isinstance(exc, WorkcellInvalid):
        return EXIT_INVALID, "\n".join(d.format() for d in exc.diagnostics)
    if isinstance(exc, CliError):
        return exc.code, str(exc)
    if isinstance(
        exc,
        RunError
        | SensingError
        | TeachAreasError
        | ComponentError
        | LibraryError
        | PredictionOptionsError
        | OSError,
    ):
        return EXIT_FAILED, str(exc)
    return EXIT_FAILED, (
        f"unexpected {type(exc).__name__}: {exc} (this is a bug in reachflow or a plugin; "
        "run again with --debug for the traceback and report it)"
    )


def _pre_parser() -> argparse.ArgumentParser:
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--no-plugin", action="append", default=[])
    return pre


def build_parser(host: PluginHost) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="reachflow",
        description=(
            "Predict which key-area an operator's hand is reaching for and pause a robot "
            "heading there. Not a safety function."
        ),
    )
    parser.add_argument("--version", action="version", version=f"reachflow {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    parser.add_argument(
        "--no-plugin",
        action="append",
        default=[],
        metavar="NAME",
        help="do not load the plugin with this entry-point name (repeatable)",
    )
    parser.add_argument(
        "--quiet", "-q",
        action="store_true",
        help="no progress bar (it is shown only when stderr is a terminal anyway)",
    )
    parser.add_argument(
        "--strict-plugins",
        action="store_true",
        help="fail when any installed plugin failed to load (for CI)",
    )
    sub = parser.add_subparsers(title="commands", metavar="COMMAND")

    p = sub.add_parser(
        "run", help="run a workcell", description="Run a workcell until its data ends."
    )
    p.add_argument("workcell", type=Path, help="workcell YAML file")
    p.add_argument("--events", type=Path, action="append", default=[], metavar="FILE",
                   help="also write the event log to FILE (JSON lines)")
    p.add_argument("--no-predict", action="store_true",
                   help="predict and log, but never let a prediction pause the robot (baseline)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    _add_set(p)
    p.add_argument(
        "--fresh",
        action="store_true",
        help="start from an empty motion library: the workcell's library file is neither "
        "read nor written (reproducible runs)",
    )
    p.add_argument(
        "--guard",
        choices=("distance",),
        help="run the distance-only safeguard (speed and separation monitoring, "
        "docs/safeguard.md) instead of prediction: predictions are logged but never pause "
        "the robot; the workcell's `guard:` options apply, or the defaults",
    )
    p.add_argument(
        "--fits",
        choices=("thread", "process"),
        default="thread",
        help="where learning's fits and library saves run beside the sample path: on a "
        "worker thread (the default) or in a child process, off the sample thread's GIL "
        "(shorter stalls on a machine with a core to spare; docs/architecture.md)",
    )
    p.add_argument(
        "--compare",
        action="store_true",
        help=(
            "run twice from the same start, with prediction and then without (--no-predict), "
            "and print both summaries side by side (with --guard distance a third run, the "
            "distance guard); the library file is read, not written; the other runs' event "
            "logs get a '-no-predict' ('-guard') suffix and they skip the workcell's outputs"
        ),
    )
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("validate", help="check workcell files without running them")
    p.add_argument("workcells", type=Path, nargs="+", metavar="WORKCELL",
                   help="workcell YAML files; exit 0 when all are valid, 2 otherwise")
    _add_set(p)
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser(
        "eval",
        help="replay a workcell's data and judge its predictions",
        description=(
            "Replay the workcell's sensor data with an empty motion library (learning online, "
            "the library file is neither read nor written), derive the ground truth from the "
            "track itself and judge each prediction method as docs/evaluation.md defines."
        ),
    )
    p.add_argument("workcell", type=Path)
    p.add_argument(
        "--json", action="store_true", help="print figures and per-reach records as JSON"
    )
    p.add_argument("--method", action="append", default=[], metavar="NAME",
                   help="method(s) to judge (default: the workcell's method, thesis and "
                   "thesis-aligned)")
    _add_set(p)
    p.set_defaults(func=cmd_eval)

    p = sub.add_parser("plugins", help="list installed plugins, their types, hooks and load errors")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_plugins)

    p = sub.add_parser(
        "schema", help="print the workcell JSON Schema composed from installed plugins"
    )
    p.set_defaults(func=cmd_schema)

    p = sub.add_parser(
        "simulate",
        help="write a positions CSV of the built-in simulated operator for a workcell's areas",
    )
    p.add_argument("workcell", type=Path, help="workcell YAML file whose areas the operator uses")
    p.add_argument("--out", type=Path, required=True,
                   help="CSV file to write (t,x,y,z); an existing one needs --force")
    p.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    p.add_argument("--reaches", type=int, default=60, help="reaches between areas to simulate")
    p.add_argument("--seed", type=int, default=0,
                   help="random seed: the same seed, the same session")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser(
        "record",
        help="save what the workcell's sensor delivers, to replay later",
        description=(
            "Record the workcell's sensor: RGB-D frames into a new recording folder "
            "(replay with `sensor: {type: replay, frames: OUT}`), hand positions into a "
            "CSV (replay with `sensor: {type: replay, positions: OUT}`). The workcell runs "
            "as with `run --no-predict` (robot included unless --no-robot) while the "
            "sensor's data is saved. Stops at --duration, --count, the end of the data, or "
            "Ctrl-C, keeping what it has."
        ),
    )
    p.add_argument("workcell", type=Path)
    p.add_argument("out", type=Path, help="new folder (frames) or new CSV file (positions)")
    p.add_argument("--duration", type=float, metavar="S",
                   help="stop after S seconds of the sensor's time")
    p.add_argument("--count", type=int, metavar="N", help="stop after N frames or samples")
    p.add_argument("--no-robot", action="store_true",
                   help="leave the workcell's robot and task out (a live sensor needs neither)")
    p.add_argument("--events", type=Path, action="append", default=[], metavar="FILE",
                   help="also write the recording run's event log to FILE")
    _add_set(p)
    p.set_defaults(func=cmd_record)

    teach = sub.add_parser("teach", help="teach workcell entries by showing them")
    what = teach.add_subparsers(title="what to teach", metavar="WHAT")
    p = what.add_parser(
        "areas",
        help="set key-area centres by holding the hand still over each spot",
        description=(
            "For each key-area, hold the tracked hand still over its spot when asked; the "
            "command averages the samples, shows their spread, and after you confirm "
            "writes the centres into the workcell, keeping its comments and layout."
        ),
    )
    p.add_argument("workcell", type=Path)
    p.add_argument("--area", action="append", default=[], metavar="NAME",
                   help="teach only this area (repeatable; default: every area)")
    p.add_argument("--hold", type=float, default=2.0, metavar="S",
                   help="seconds of still hand to average per area (default 2)")
    p.set_defaults(func=cmd_teach_areas)
    add_teach_frame(what)
    add_teach_base(what)

    p = sub.add_parser(
        "graph",
        help="show a workcell's run graph: its stages, what each consumes, produces and needs",
        description=(
            "Print the run graph of a workcell from the file and the installed plugins "
            "alone (nothing is opened): every stage in the order a hand sample meets it, "
            "what it consumes and produces, and which services it provides and needs."
        ),
    )
    p.add_argument("workcell", type=Path)
    p.add_argument("--format", choices=("text", "json", "dot"), default="text",
                   help="text (default), JSON, or Graphviz dot for a picture")
    p.set_defaults(func=cmd_graph)

    host.add_commands(sub)
    _describe_commands(sub)
    return parser


def _add_set(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
        help="override one option of the workcell, a dotted key and a YAML value "
        "(--set sensor.seed=3, --set robot.speed=0.5); repeatable, checked like the file",
    )


def _describe_commands(sub: Any) -> None:
    """Every subcommand's ``--help`` gets a description (its one-line help, when it has
    none of its own) and shows option defaults."""
    helps = {action.dest: action.help for action in sub._choices_actions}
    for name, command in sub.choices.items():
        command.formatter_class = _HelpFormatter
        if command.description is None and helps.get(name):
            command.description = f"{helps[name][0].upper()}{helps[name][1:]}."
        for action in command._actions:
            if isinstance(action, argparse._SubParsersAction):
                _describe_commands(action)


# ---------------------------------------------------------------------- commands


def _overrides(args: argparse.Namespace) -> list[Any]:
    """The command's ``--set`` arguments, parsed; a malformed one ends the command."""
    from reachflow.workcell.overrides import OverrideError, parse_overrides

    try:
        return parse_overrides(getattr(args, "overrides", []))
    except OverrideError as exc:
        raise CliError(str(exc), EXIT_INVALID) from None


def _load(
    path: Path, host: PluginHost, *, making: Path | None = None, args: Any = None
) -> Workcell:
    """The validated workcell, with the command's ``--set`` overrides (``args``); its
    warnings go to stderr, its errors end the command. ``making``: the file this command
    writes, so a warning that it is missing is moot."""
    from reachflow.workcell import WorkcellInvalid, check_workcell

    overrides = _overrides(args) if args is not None else []
    result = check_workcell(path, host, overrides)
    if result.workcell is None:
        raise WorkcellInvalid(result.diagnostics)
    for diagnostic in result.diagnostics:
        if making is not None and str(making.resolve()) in diagnostic.message:
            continue
        print(diagnostic.format(), file=sys.stderr)
    return result.workcell


def cmd_run(args: argparse.Namespace) -> int:
    from reachflow.run import RunOptions

    guard_only = args.guard == "distance"
    if args.compare and args.no_predict:
        raise CliError("--compare already runs without prediction; drop --no-predict", 2)
    if guard_only and args.no_predict:
        raise CliError("--guard distance already keeps predictions from pausing the "
                       "robot; drop --no-predict", 2)
    workcell = _load(args.workcell, args.host, args=args)
    library = not args.fresh
    in_child = args.fits == "process"
    if guard_only:
        _check_guard_robot(workcell, args.host)
    if args.compare:
        columns: list[tuple[str, Any, str]] = [
            ("predict", RunOptions(event_logs=list(args.events), save_library=False,
                                   use_library_file=library, learner_process=in_child),
             "with prediction"),
            ("no_predict", RunOptions(
                predict=False, guard=False,
                event_logs=[_suffixed(p, "-no-predict") for p in args.events],
                save_library=False, use_library_file=library, use_outputs=False,
                learner_process=in_child,
            ), "without"),
        ]
        if guard_only:
            columns.append(("guard", RunOptions(
                predict=False, guard=True,
                event_logs=[_suffixed(p, "-guard") for p in args.events],
                save_library=False, use_library_file=library, use_outputs=False,
                learner_process=in_child,
            ), "distance guard"))
        outcomes = [_run_reporting(workcell, args, o, label) for _, o, label in columns]
        summaries = [outcome.summary for outcome in outcomes]
        if args.json:
            keyed = {key: s for (key, _, _), s in zip(columns, summaries, strict=True)}
            print(json.dumps(keyed, indent=2))
        else:
            print(format_comparison(*summaries))
    else:
        options = RunOptions(
            predict=not (args.no_predict or guard_only),
            guard=True if guard_only else None,
            event_logs=list(args.events),
            use_library_file=library,
            learner_process=in_child,
        )
        outcomes = [_run_reporting(workcell, args, options, "run")]
        summary = outcomes[0].summary
        print(json.dumps(summary, indent=2) if args.json else format_summary(summary))
    if not args.json:
        for path in dict.fromkeys(p for outcome in outcomes for p in outcome.files):
            print(f"wrote {path}")
    failures = [outcome.failure for outcome in outcomes if outcome.failure]
    if failures:
        raise CliError(failures[0], EXIT_FAILED)
    return EXIT_OK


def _check_guard_robot(workcell: Workcell, host: PluginHost) -> None:
    """``--guard distance`` on a robot it cannot measure or slow: say so before opening."""
    from reachflow.workcell.guard_check import guard_robot_problem

    robot = host.component_type("robot", workcell.robot.type) if workcell.robot else None
    problem = guard_robot_problem(robot)
    if problem is not None:
        raise CliError(f"--guard distance: {problem}", EXIT_INVALID)


@dataclasses.dataclass
class _Outcome:
    summary: dict[str, Any]
    files: list[Path]
    failure: str | None = None
    """An output that failed while the run finished (the summary is still there)."""


def _run_reporting(
    workcell: Workcell, args: argparse.Namespace, options: Any, label: str
) -> _Outcome:
    """One run, with its progress on a terminal and trouble (lost data, lost links, bus
    errors) on stderr; an output failing at the end does not hide the summary."""
    from reachflow.run import OutputFailed, Run

    progress = _progress(args, label)
    reporter = _TroubleReporter(progress.write if progress else _say)
    options.observers.append(reporter)
    options.progress = progress
    run = Run(workcell, args.host, options)
    try:
        summary = run.execute()
        return _Outcome(summary, run.files)
    except OutputFailed as exc:
        return _Outcome(exc.summary, exc.files, str(exc))
    finally:
        if progress is not None:
            progress.close()
        reporter.finish()


def _progress(args: argparse.Namespace, label: str) -> Any:
    from reachflow.progress import RunProgress, wants_progress

    return RunProgress(label) if wants_progress(args.quiet) else None


def _say(line: str) -> None:
    print(line, file=sys.stderr)


def _suffixed(path: Path, suffix: str) -> Path:
    return path.with_name(f"{path.stem}{suffix}{path.suffix}")


class _TroubleReporter:
    """Shows trouble on stderr while a run goes on: bus errors, a lost device or robot
    link, lost hand data are things the person at the bench must see, not only the log.

    Pauses for lost hand data come in bursts (79 in a 30-minute soak): the first
    :data:`LOST_SHOWN` are shown, the rest counted and reported in one line at the end.
    Echoed text (a Dashboard banner, a sensor's message) is cut to :data:`ECHO_CHARS`.
    """

    LOST_SHOWN = 3
    ECHO_CHARS = 300

    def __init__(self, say: Any = _say) -> None:
        self._say = say
        self._perception_lost = False
        self._lost_count = 0
        self._lost_last_t = 0.0

    @hookimpl
    def reachflow_event(self, event: dict[str, Any]) -> None:
        if event["type"] == "robot":
            reason = str(event.get("reason", ""))
            lost = reason.startswith("perception lost: no hand data")
            if lost and not self._perception_lost:
                self._lost_count += 1
                self._lost_last_t = float(event["t"])
                if self._lost_count <= self.LOST_SHOWN:
                    more = (" (further pauses for lost hand data are counted, not shown)"
                            if self._lost_count == self.LOST_SHOWN else "")
                    self._say(f"reachflow: t={event['t']:.2f}: robot paused, "
                              f"{clip(reason, self.ECHO_CHARS)}{more}")
            self._perception_lost = lost
            if event.get("state") == "lost":
                self._say(f"reachflow: t={event['t']:.2f}: robot link lost: "
                          f"{clip(reason, self.ECHO_CHARS)}")
        elif event["type"] == "warning":
            self._say(f"reachflow: warning at t={event['t']:.2f}: "
                      f"{clip(str(event['message']), self.ECHO_CHARS)}")
        elif event["type"] == "sensor":
            self._say(
                f"reachflow: sensor {event.get('status', '')} at t={event['t']:.2f}: "
                f"{clip(str(event.get('message', '')), self.ECHO_CHARS)}"
            )

    def finish(self) -> None:
        """The one line for the pauses not shown."""
        hidden = self._lost_count - self.LOST_SHOWN
        if hidden > 0:
            self._say(f"reachflow: {hidden} more robot pauses for lost hand data, the last "
                      f"at t={self._lost_last_t:.2f} ({self._lost_count} in all; the event "
                      "log has each)")


def clip(text: str, limit: int) -> str:
    """``text`` on one line, cut to ``limit`` characters with the length said."""
    text = " ".join(text.split())
    if len(text) <= limit:
        return text
    return f"{text[:limit]}… ({len(text):,} characters)"


def cmd_graph(args: argparse.Namespace) -> int:
    from reachflow.graph import describe
    from reachflow.graph_format import format_dot, format_json, format_text

    workcell = _load(args.workcell, args.host)
    formatter = {"text": format_text, "json": format_json, "dot": format_dot}[args.format]
    print(formatter(workcell.name, describe(workcell, args.host)), end="")
    if args.format != "dot":
        print()
    return EXIT_OK


def cmd_validate(args: argparse.Namespace) -> int:
    from reachflow.workcell import validate_file

    status = EXIT_OK
    overrides = _overrides(args)
    for path in args.workcells:
        diagnostics = validate_file(path, args.host, overrides)
        for d in diagnostics:
            print(d.format(), file=sys.stderr)
        if any(d.severity == "error" for d in diagnostics):
            status = EXIT_INVALID
        else:
            print(f"{path}: valid")
    return status


def cmd_eval(args: argparse.Namespace) -> int:
    from reachflow.compare import evaluate_workcell, format_evaluation

    workcell = _load(args.workcell, args.host, args=args)
    report = evaluate_workcell(
        workcell, args.host, methods=args.method or None,
        progress=lambda label: _progress(args, label),
    )
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(format_evaluation(report))
    return EXIT_OK


def cmd_record(args: argparse.Namespace) -> int:
    from reachflow.record import record

    workcell = _load(args.workcell, args.host, args=args)
    result = record(
        workcell,
        args.host,
        args.out,
        duration_s=args.duration,
        max_count=args.count,
        use_robot=not args.no_robot,
        event_logs=args.events,
        observers=[_TroubleReporter()],
    )
    what = "frames" if result.kind == "frames" else "samples"
    print(
        f"recorded {result.count} {what} ({result.duration_s:.1f} s, {result.ended_by}) "
        f"to {result.path}"
    )
    return EXIT_OK


def cmd_teach_areas(args: argparse.Namespace) -> int:
    from reachflow.sensing import open_hand_stream
    from reachflow.teach_areas import teach_areas

    workcell = _load(args.workcell, args.host)
    reporter = _TroubleReporter()
    with open_hand_stream(workcell, args.host, reporter.reachflow_event) as (stream, _clock):
        # Idle ticks (None) go through: they let teaching time out on a dead sensor.
        teach_areas(
            args.workcell,
            stream.samples(),
            areas=args.area or None,
            hold_s=args.hold,
            ask=input,
            say=print,
            host=args.host,
        )
    return EXIT_OK


def cmd_plugins(args: argparse.Namespace) -> int:
    host: PluginHost = args.host
    infos = [info.as_dict() for info in host.plugins.values()]
    if args.json:
        print(json.dumps(infos, indent=2))
        return EXIT_OK
    for info in infos:
        status = f"FAILED: {info['error']}" if info["error"] else "ok"
        print(f"{info['name']}  ({info['distribution']} {info['version']})  {status}")
        if info["component_types"]:
            print(f"    types: {', '.join(info['component_types'])}")
        if info["hooks"]:
            print(f"    hooks: {', '.join(info['hooks'])}")
    return EXIT_OK


def cmd_schema(args: argparse.Namespace) -> int:
    from reachflow.workcell import composed_schema

    print(json.dumps(composed_schema(args.host), indent=2))
    return EXIT_OK


def cmd_simulate(args: argparse.Namespace) -> int:
    from reachflow.simulate import simulate_for_workcell, write_csv

    if args.reaches < 1:
        raise CliError("--reaches must be at least 1", EXIT_INVALID)
    if args.out.is_dir():
        raise CliError(f"--out {args.out}: is a folder; give a CSV file name", EXIT_INVALID)
    if args.out.exists() and not args.force:
        raise CliError(
            f"--out {args.out}: the file exists; add --force to overwrite it, or choose "
            "another name",
            EXIT_INVALID,
        )
    workcell = _load(args.workcell, args.host, making=args.out)
    session = simulate_for_workcell(workcell, reaches=args.reaches, seed=args.seed)
    write_csv(args.out, session)
    print(f"wrote {len(session.times)} samples, {args.reaches} reaches: {args.out}")
    return EXIT_OK


# ---------------------------------------------------------------------- printing


SUMMARY_ROWS = [
    ("duration_s", "time covered by the data (s)"),
    ("samples", "hand samples"),
    ("lost_samples", "samples without a hand"),
    ("jumped_samples", "samples dropped off the hand's track"),
    ("reaches", "reaches between areas"),
    ("learnt", "motion classes learnt"),
    ("predictions", "predictions naming an area"),
    ("critical_reaches", "judged reaches to critical areas"),
    ("in_time_rate", "predicted in time"),
    ("wrong_rate", "wrong (another critical area named)"),
    ("false_stops", "false stops on neutral reaches"),
    ("stray_stops", "stray stops (named, then the hand stayed)"),
    ("median_lead_s", "median lead (s)"),
    ("stops", "robot stops caused by the operator"),
    ("perception_stops", "robot pauses for lost hand data"),
    ("guard_stops", "robot stops by the distance guard"),
    ("slowed_s", "robot below full speed, any reason (s)"),
    ("paused_s", "robot paused (s)"),
    ("yields", "robot retreats (yield)"),
    ("slowdowns", "robot slowed for a predicted reach"),
    ("held_justified_s", "held, the hand was or came there (s)"),
    ("held_unjustified_s", "held, the hand never came (s)"),
    ("held_perception_s", "held for lost hand data (s)"),
    ("idle_s", "robot idle, nothing to do (s)"),
    ("robot_idle_s", "robot not moving, any reason (s)"),
    ("motions_completed", "robot motions completed"),
    ("tasks_completed", "tasks completed"),
    ("redirects", "jobs redirected around a held slot"),
    ("contacts", "contacts"),
    ("contacts_moving", "contacts with the arm moving"),
    ("min_distance_m", "closest hand-robot distance (m, < 0 inside)"),
    ("reach_closest_m", "closest per reach, min/p10/p50 (m)"),
    ("reaches_in_contact", "reaches closer than the contact distance"),
    ("frames_paired", "frames paired (colour with depth)"),
    ("color_dropped", "colour images without a depth partner"),
    ("depth_dropped", "depth images without a colour partner"),
    ("frames_replayed", "frames replayed from the recording"),
    ("frames_processed", "frames processed by the pose model"),
    ("frames_dropped", "frames dropped (pose model busy)"),
    ("frame_outcomes", "frame outcomes"),
    ("pose_ms_p50", "pose model per frame, p50 (ms)"),
    ("pose_ms_p99", "pose model per frame, p99 (ms)"),
]


def format_comparison(
    predict: dict[str, Any], baseline: dict[str, Any], guard: dict[str, Any] | None = None
) -> str:
    """Summaries side by side: what prediction changed, and (with ``--guard distance``)
    what the distance-only safeguard does instead."""
    summaries = [predict, baseline] + ([guard] if guard is not None else [])
    heads = ["with prediction", "without", "distance guard"][: len(summaries)]
    methods = [str(predict.get("method")), "(--no-predict)", "(--guard)"][: len(summaries)]
    lines = [
        f"{'':<42}" + "".join(f" {h:>16}" for h in heads),
        f"  {'method':<40}" + "".join(f" {m:>16}" for m in methods),
    ]
    for key, label in SUMMARY_ROWS:
        if all(s.get(key) is None for s in summaries):
            continue
        cells = [_fmt(key, s[key]) if s.get(key) is not None else "-" for s in summaries]
        lines.append(f"  {label:<40}" + "".join(f" {c:>16}" for c in cells))
    return "\n".join(lines)


def format_summary(summary: dict[str, Any]) -> str:
    lines = [f"run ended: {summary.get('ended_by', '?')}  (method: {summary.get('method')})"]
    for key, label in SUMMARY_ROWS:
        if key in summary and summary[key] is not None:
            lines.append(f"  {label:<40} {_fmt(key, summary[key])}")
    return "\n".join(lines)


def _fmt(key: str, value: Any) -> str:
    if key == "reach_closest_m" and isinstance(value, dict):
        return "/".join(f"{value[k]:.2f}" for k in ("min", "p10", "p50"))
    if isinstance(value, dict):
        return ", ".join(f"{k}: {v}" for k, v in value.items()) or "-"
    if key.endswith("_rate") and isinstance(value, float):
        return f"{100 * value:.1f} %"
    if isinstance(value, float):
        return f"{value:.2f}"
    return str(value)
