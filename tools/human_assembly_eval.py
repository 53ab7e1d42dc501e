"""Build a real-operator evaluation set from the human-assembly recordings.

    .venv/bin/python tools/human_assembly_eval.py ../shared/data/human-assembly \\
        --human 1 --side right --name real-assembly-h1

For the trials of one person and one wrist, this finds where the wrist dwells (smoothed
speed below a threshold for a minimum time), places key-areas where the dwells fall
(vertical cylinders, none overlapping, each dwell of an area inside it), and writes a
positions replay CSV (``t,x,y,z``) and a prediction-only eval workcell that replays it.
The ground truth is the track itself, as for every eval workcell: the judge takes the
area the wrist entered next. The same data and options give byte-identical files.

Why the choices (docs/sensor-noise.md and docs/evaluation.md have the figures):

- Frames are timed at :data:`human_assembly.FRAME_RATE_HZ` (the files have no
  timestamps; the rate is estimated from the reaches).
- Positions go from the camera's optical frame (x right, y down, z depth) to the sensor
  frame of DESIGN.md (x forward from the camera, y left, z up): x = z_o, y = -x_o,
  z = -y_o. The camera's tilt is not in the data, so it is taken as level; the workcell
  needs no ``frame:`` block because the CSV is already in its frame.
- The pose model's gross errors (the wrist keypoint on the background or on a fixed
  spot, for a frame or a second; :func:`human_assembly.gross_errors`) are written as
  lost samples, as a front end that gates implausible jumps would report them; else one
  wrong sample inside an area makes a visit the operator never made.
- Trials follow each other with :data:`GAP_S` of lost samples between them. Each trial
  after the first begins with its first stay in the area the previous trial left the
  hand in, so no reach spans a gap: the hand's way between two recordings was never
  seen, and an area-to-area jump over seconds of lost samples is no reach to judge.
- Areas: ``rest`` holds most of the trials' first dwells, ``assembly`` is the most
  visited of the others (where the hand keeps coming back to, the object being built):
  the operator's own places, neutral. Every other area (``spotN``) is a place the hand
  fetches from and goes back from, the pieces a robot would also serve: critical.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from reachflow.geometry import Area

sys.path.insert(0, str(Path(__file__).resolve().parent))
import human_assembly as ha

ROOT = Path(__file__).resolve().parents[1]
OUT_DIR = ROOT / "workcells" / "eval" / "real"
GAP_S = 5.0
"""Lost samples between two trials: longer than ``tracking.max_motion_s`` and ``ttl_s``,
so nothing of one trial is in the next one's window."""


@dataclass(frozen=True)
class Settings:
    """How still is a dwell, and how dwells become areas (SI units)."""

    rate_hz: float = ha.FRAME_RATE_HZ
    smooth_s: float = 0.3
    """Centred moving average before the speed is taken: at 2-3 mm of jitter per axis the
    frame-to-frame speed of a still wrist is near 10 cm/s; averaged, below 1 cm/s."""
    speed_span_s: float = 0.2
    """Speed from smoothed positions this far apart (centred)."""
    still_mps: float = 0.045
    """Below this smoothed speed the wrist is still: a fifth of the clean operator's peak
    speed on these short reaches (0.15-0.3 m/s at 30 Hz)."""
    min_dwell_s: float = 0.3
    """A still spell this long is a dwell (a grasp or a placement takes longer)."""
    radius_m: float = 0.015
    """Radius of every area. The dwell spots are clumps 4-9 cm apart; larger areas swallow
    the rest spot or leave no gap between neighbours."""
    height_m: float = 0.03
    """Height offset of every area (allowed |z - centre z|): the resting wrist sits 5 cm
    lower than the working one, and that is what tells the rest spot apart."""
    gap_m: float = 0.01
    """Least clearance between two areas (beside or above): 3-4 standard deviations of the
    jitter, so a wrist resting at one rim does not flicker into the next area."""
    margin_m: float = 0.005
    """A dwell's centre lies at least this far inside its area's rim, top and bottom, so
    most of its jittery samples are inside too (about 2 jitter standard deviations)."""
    min_dwells: int = 5
    """Fewer dwells than this make no area (a spot visited once or twice is no key-area)."""


@dataclass
class Dwell:
    trial: int
    """Index into the trials the set was built from."""
    start: int
    end: int
    """Frames of the trial, inclusive (after its cut, see :class:`EvalSet`)."""
    centre: np.ndarray
    """Median of its samples, workcell frame."""
    area: str | None = None
    span_s: tuple[float, float] | None = None
    """First and last time of the dwell in the replay (None: not in the replay)."""


@dataclass
class EvalSet:
    name: str
    side: str
    trials: list[ha.Trial]
    """Trials in the replay, in order."""
    areas: dict[str, Area]
    dwells: list[Dwell]
    """The dwells of the areas that are in the replay."""
    times: np.ndarray
    positions: np.ndarray
    """(samples, 3) workcell frame, NaN where lost, rounded as the CSV holds them."""
    trial_spans: list[tuple[float, float]] = field(default_factory=list)
    """(first t, last t) of every trial in the replay."""
    cut_frames: list[int | None] = field(default_factory=list)
    """Frames cut from each trial's start; None: the trial never visits the area the
    previous one ended in, and is left out."""
    gross_errors: int = 0


def to_workcell(points: np.ndarray) -> np.ndarray:
    """Camera optical frame -> DESIGN.md's sensor frame (x forward, y left, z up)."""
    return np.stack([points[:, 2], -points[:, 0], -points[:, 1]], axis=1)


def find_dwells(points: np.ndarray, settings: Settings, trial: int = 0) -> list[Dwell]:
    """Still spells of at least ``min_dwell_s`` (:func:`human_assembly.still_runs`)."""
    rate = settings.rate_hz
    spells = ha.still_runs(
        points,
        smooth_frames=round(settings.smooth_s * rate),
        span_frames=round(settings.speed_span_s * rate),
        still_m_per_frame=settings.still_mps / rate,
        min_frames=round(settings.min_dwell_s * rate),
    )
    dwells = []
    for first, last in spells:
        samples = points[first : last + 1]
        samples = samples[ha.valid(samples)]
        if len(samples) >= settings.min_dwell_s * rate / 2:
            dwells.append(Dwell(trial, first, last, np.median(samples, axis=0)))
    return dwells


Placed = tuple[np.ndarray, list[Dwell]]


def place_areas(dwells: list[Dwell], settings: Settings) -> list[Placed]:
    """(centre, dwells) of areas of one size where most dwells fall, none overlapping.

    The dwell spots of a seated assembly are clumps a few centimetres apart with stray
    dwells between them, so clusters grown by linking near dwells chain into one.
    Instead, greedily: the spot with the most free dwell centres within ``radius_m -
    margin_m`` horizontally and ``height_m - margin_m`` vertically (a candidate starts
    at a dwell centre and moves to its members' mean a few times) becomes an area, if it
    is ``gap_m`` clear of every area so far; stop when the best spot has fewer than
    ``min_dwells``. Dwells in no area stay unassigned: the hand stopped there, but too
    rarely for a key-area. Ties go to the earlier dwell, so it is deterministic.
    """
    centres = np.array([d.centre for d in dwells]).reshape(-1, 3)
    free = np.ones(len(dwells), dtype=bool)
    placed: list[Placed] = []

    def members(centre: np.ndarray) -> np.ndarray:
        near = np.linalg.norm(centres[:, :2] - centre[:2], axis=1) <= (
            settings.radius_m - settings.margin_m
        )
        level = np.abs(centres[:, 2] - centre[2]) <= settings.height_m - settings.margin_m
        return np.flatnonzero(near & level & free)

    def clear(centre: np.ndarray) -> bool:
        return all(
            np.linalg.norm(centre[:2] - c[:2]) >= 2 * settings.radius_m + settings.gap_m
            or abs(centre[2] - c[2]) >= 2 * settings.height_m + settings.gap_m
            for c, _ in placed
        )

    while True:
        best: tuple[np.ndarray, np.ndarray] | None = None
        for i in np.flatnonzero(free):
            centre = centres[i]
            for _ in range(5):  # mean-shift towards the middle of the clump
                m = members(centre)
                if len(m) == 0:
                    break
                centre = np.r_[centres[m, :2].mean(axis=0), np.median(centres[m, 2])]
            m = members(centre)
            if len(m) and clear(centre) and (best is None or len(m) > len(best[1])):
                best = (centre, m)
        if best is None or len(best[1]) < settings.min_dwells:
            return placed
        centre, m = best
        free[m] = False
        placed.append((centre, [dwells[k] for k in m]))


def name_areas(
    placed: list[Placed], first_dwells: list[Dwell], settings: Settings
) -> dict[str, Area]:
    """``rest`` (holds most first dwells of trials), ``assembly`` (most dwells of the
    others), then ``spot1``… (critical) along y, across the operator's front."""
    groups = [g for _, g in placed]
    starts = Counter(i for d in first_dwells for i, g in enumerate(groups) if d in g)
    rest = min(starts, key=lambda i: (-starts[i], i)) if starts else None
    others = [i for i in range(len(groups)) if i != rest]
    hub = min(others, key=lambda i: (-len(groups[i]), i)) if others else None
    spots = sorted((i for i in others if i != hub), key=lambda i: placed[i][0][1])
    names = {i: f"spot{n}" for n, i in enumerate(spots, start=1)}
    if rest is not None:
        names[rest] = "rest"
    if hub is not None:
        names[hub] = "assembly"
    areas = {}
    order = sorted(names, key=lambda i: (names[i] != "rest", names[i] != "assembly", names[i]))
    for i in order:
        centre, group = placed[i]
        name = names[i]
        areas[name] = Area(
            name,
            tuple(round(float(v), 3) + 0.0 for v in centre),  # type: ignore[arg-type]
            settings.radius_m,
            settings.height_m,
            critical=name not in ("rest", "assembly"),
        )
        for d in group:
            d.area = name
    return areas


def stays(times: np.ndarray, points: np.ndarray, areas: dict[str, Area]) -> list[tuple]:
    """(area, first t inside, last t inside) of every stay, as the tracker and the judge
    see them: a valid sample inside an area (the first in workcell order) enters it, and
    leaving an area and coming back with no other area between is one stay."""
    found: list[list] = []
    for t, p in zip(times, points, strict=True):
        if np.isnan(p).any():
            continue
        here = next((a.name for a in areas.values() if a.contains(p)), None)
        if here is None:
            continue
        if found and found[-1][0] == here:
            found[-1][2] = t
        else:
            found.append([here, t, t])
    return [tuple(f) for f in found]


def build_set(
    trials: list[ha.Trial], side: str, name: str, settings: Settings, keep_gross: bool = False
) -> EvalSet:
    """Dwells, areas and the replay track of one wrist over ``trials``, in order."""
    tracks, dwells, gross = [], [], 0
    for k, trial in enumerate(trials):
        points = trial.wrist(side)
        errors = ha.gross_errors(points)
        gross += int(errors.sum())
        clean = to_workcell(np.where(errors[:, None], np.nan, points))
        tracks.append(np.round(to_workcell(points) if keep_gross else clean, 5))
        dwells += find_dwells(clean, settings, trial=k)
    placed = place_areas(dwells, settings)
    firsts = [next(d for d in dwells if d.trial == k) for k in range(len(trials))
              if any(d.trial == k for d in dwells)]
    areas = name_areas(placed, firsts, settings)
    times, positions, spans, cuts, kept = [], [], [], [], []
    last: str | None = None
    t_end = 0.0
    for k, track in enumerate(tracks):
        trial_stays = stays(np.arange(len(track)), track, areas)
        cut = 0 if last is None else next(
            (int(first) for area, first, _ in trial_stays if area == last), None
        )
        cuts.append(cut)
        if cut is None:
            continue
        later = [area for area, first, _ in trial_stays if first >= cut]
        last = later[-1] if later else last
        part = track[cut:]
        if times:
            gap = np.arange(1, round(GAP_S * settings.rate_hz)) / settings.rate_hz
            times.append(t_end + gap)
            positions.append(np.full((len(gap), 3), np.nan))
            t_end += GAP_S
        t = t_end + np.arange(len(part)) / settings.rate_hz
        times.append(t)
        positions.append(part)
        spans.append((float(t[0]), float(t[-1])))
        kept.append(trials[k])
        for d in dwells:
            if d.trial == k:
                d.start -= cut
                d.end -= cut
                if d.start >= 0:
                    d.span_s = (float(t[d.start]), float(t[d.end]))
        t_end = float(t[-1])
    used = [d for d in dwells if d.area and d.span_s is not None]
    return EvalSet(
        name, side, kept, areas, used, np.round(np.concatenate(times), 6),
        np.concatenate(positions), spans, cuts, gross,
    )


# ---------------------------------------------------------------------- what the set is


def reaches(evalset: EvalSet) -> list[dict]:
    """Reaches between different areas as DESIGN.md's judge counts them: ``judged`` is
    false for the first of each motion class; ``across_gap`` marks a reach spanning the
    gap between two trials (there should be none)."""
    out, seen = [], set()
    found = stays(evalset.times, evalset.positions, evalset.areas)
    for (a, _, leave), (b, enter, _) in itertools.pairwise(found):
        out.append({
            "origin": a, "target": b, "t_leave": float(leave), "t_enter": float(enter),
            "transit_s": float(enter - leave), "critical": evalset.areas[b].critical,
            "judged": (a, b) in seen,
            "across_gap": any(leave < s[0] <= enter for s in evalset.trial_spans),
        })
        seen.add((a, b))
    return out


def min_distance_m(areas: dict[str, Area]) -> float:
    """``tracking.min_distance_m`` for these areas: half the shortest distance between two
    centres, to the centimetre. The default 8 cm is longer than every reach here, so no
    prediction would ever be allowed before the hand arrives."""
    centres = [a.center[:2] for a in areas.values()]
    shortest = min((math.dist(a, b) for a, b in itertools.combinations(centres, 2)), default=0.04)
    return max(0.01, math.floor(50 * shortest) / 100)


def describe(evalset: EvalSet) -> str:
    """Areas, distances, reaches and transit times, as a plain-text report."""
    lost = int(np.isnan(evalset.positions).any(axis=1).sum())
    cuts = ", ".join("left out" if c is None else str(c) for c in evalset.cut_frames)
    lines = [
        f"set {evalset.name}: {evalset.side} wrist, {len(evalset.trials)} trials, "
        f"{len(evalset.times)} samples, {evalset.times[-1]:.1f} s",
        f"  gross errors written as lost: {evalset.gross_errors}; lost rows (gaps included): "
        f"{lost}",
        f"  frames cut from each trial's start (to begin where the last one ended): {cuts}",
        f"  {'area':<10}{'centre [x, y, z] m':<28}{'radius':>8}{'height':>8}{'dwells':>8}"
        "  critical",
    ]
    for a in evalset.areas.values():
        n = sum(d.area == a.name for d in evalset.dwells)
        lines.append(f"  {a.name:<10}{list(a.center)!s:<28}{a.radius:>8.3f}{a.height:>8.3f}"
                     f"{n:>8}  {a.critical}")
    lines.append("  horizontal centre distances / rim gaps, cm:")
    for a, b in itertools.combinations(evalset.areas.values(), 2):
        d = a.horizontal_distance(b)
        gap = d - a.radius - b.radius
        lines.append(f"    {a.name}-{b.name}: {100 * d:.1f} / {100 * gap:.1f}")
    rs = reaches(evalset)
    judged = [r for r in rs if r["judged"]]
    transit = np.array([r["transit_s"] for r in rs])
    lines.append(
        f"  reaches {len(rs)} ({sum(r['across_gap'] for r in rs)} across a trial gap), judged "
        f"{len(judged)} ({sum(r['critical'] for r in judged)} to a critical area), classes "
        f"{len({(r['origin'], r['target']) for r in rs})}"
    )
    if len(transit):
        q = np.percentile(transit, [25, 50, 75])
        lines.append(f"  transit (leave rim -> enter target): median {q[1]:.2f} s, quartiles "
                     f"{q[0]:.2f}-{q[2]:.2f} s")
    classes = Counter((r["origin"], r["target"]) for r in rs)
    listed = ", ".join(f"{a}->{b} {n}" for (a, b), n in sorted(classes.items()))
    lines.append(f"  classes: {listed}")
    lines.append(f"  tracking.min_distance_m: {min_distance_m(evalset.areas):g}")
    return "\n".join(lines)


# ---------------------------------------------------------------------- files


def write_csv(path: Path, evalset: EvalSet) -> None:
    """``t,x,y,z``: t to the µs, positions to 10 µm (as ``reachflow simulate`` writes),
    lost samples with empty x,y,z."""
    lines = ["t,x,y,z"]
    for t, p in zip(evalset.times, evalset.positions, strict=True):
        xyz = ",,," if np.isnan(p).any() else "," + ",".join(f"{v + 0.0:.5f}" for v in p)
        lines.append(f"{t:.6f}{xyz}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def workcell_yaml(evalset: EvalSet, csv_name: str, settings: Settings, command: str) -> str:
    """The eval workcell, with a header that says what the set is and why."""
    crit = ", ".join(n for n, a in evalset.areas.items() if a.critical) or "none"
    roles = {"rest": "rest (where the trials start)",
             "assembly": "assembly (where the hand keeps coming back to)"}
    neutral = " and ".join(roles[n] for n in evalset.areas if n in roles) or "none"
    judged = sum(r["judged"] for r in reaches(evalset))
    trials = [t.name for t in evalset.trials]
    trial_lines = [", ".join(trials[i : i + 4]) for i in range(0, len(trials), 4)]
    s = settings
    lines = [
        "# yaml-language-server: $schema=../../../schemas/workcell.schema.json",
        "#",
        f"# Evaluation set from a REAL operator: the {evalset.side} wrist of one person",
        "# assembling LEGO objects at a table, seen by a RealSense D415 with OpenPose",
        "# (human-assembly data, Intelligent Control Lab, MIT licence: LICENSE beside this",
        "# file, provenance in README.md). Trials, in order, 5 s of lost samples between them:",
        *(f"#   {line}" for line in trial_lines),
        f"# Rows timed at {s.rate_hz:g} Hz (estimated from the reaches: docs/sensor-noise.md).",
        "# Positions are in the sensor frame of DESIGN.md (x forward from the camera, y left,",
        "# z up; the camera taken as level), converted from its optical frame by x = z_o,",
        "# y = -x_o, z = -y_o: the CSV is in the workcell frame, no frame: block. The pose",
        "# model's gross errors (keypoint on the background or a fixed spot) are lost samples.",
        "#",
        f"# Areas are taught where the wrist dwelt (smoothed speed below {s.still_mps:g} m/s for",
        f"# {s.min_dwell_s:g} s): {100 * s.radius_m:g}-cm cylinders placed where most dwells "
        f"fall (at least {s.min_dwells}),",
        f"# {100 * s.gap_m:g} cm clear of each other. Neutral, the operator's own places:",
        f"#   {neutral}.",
        "# Critical, where the hand fetches pieces from (a robot would serve them too):",
        f"#   {crit}. The reaches are a few centimetres long, so",
        "# tracking.min_distance_m is half the shortest distance between two centres.",
        f"# {judged} reaches are judged. Regenerate (deterministic) with:",
        f"#   .venv/bin/python {command}",
        "#",
        f"#   reachflow eval workcells/eval/real/{evalset.name}.yaml",
        "reachflow: 1",
        f"name: eval-{evalset.name}",
        "",
        f"sensor: {{type: replay, positions: {csv_name}}}",
        "",
        "areas:                      # workcell frame (= sensor frame), metres",
    ]
    width = max(len(n) for n in evalset.areas) + 1
    for n, a in evalset.areas.items():
        centre = ", ".join(f"{v:.3f}" for v in a.center)
        tail = ", critical: true" if a.critical else ""
        lines.append(f"  {n + ':':<{width}} {{center: [{centre}], radius: {a.radius:.3f}, "
                     f"height: {a.height:.3f}{tail}}}")
    lines += [
        "",
        f"tracking: {{ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: "
        f"{min_distance_m(evalset.areas):g}}}",
        "prediction: {method: fused}",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("data", type=Path, help="the human-assembly folder (TaskN/HumanM/...)")
    parser.add_argument("--human", type=int, required=True, choices=(1, 2))
    parser.add_argument("--side", choices=("right", "left"), default="right")
    parser.add_argument("--tasks", type=int, nargs="*", help="tasks to use (default: all)")
    parser.add_argument("--name", required=True, help="set name: writes NAME.csv, NAME.yaml")
    parser.add_argument("--out", type=Path, default=OUT_DIR, help="output folder")
    parser.add_argument("--keep-gross-errors", action="store_true",
                        help="write the pose model's gross errors instead of lost samples")
    parser.add_argument("--dry-run", action="store_true", help="report only, write nothing")
    args = parser.parse_args(argv)
    trials = [
        t for t in ha.load_trials(args.data, humans=(args.human,))
        if t.usable(args.side) and (not args.tasks or t.task in args.tasks)
    ]
    settings = Settings()
    evalset = build_set(trials, args.side, args.name, settings, args.keep_gross_errors)
    print(describe(evalset))
    if args.dry_run:
        return 0
    command = " ".join([
        "tools/human_assembly_eval.py ../shared/data/human-assembly",
        f"--human {args.human} --side {args.side}",
        *([f"--tasks {' '.join(map(str, args.tasks))}"] if args.tasks else []),
        f"--name {args.name}",
        *(["--keep-gross-errors"] if args.keep_gross_errors else []),
    ])
    args.out.mkdir(parents=True, exist_ok=True)
    csv_path = args.out / f"{args.name}.csv"
    yaml_path = args.out / f"{args.name}.yaml"
    write_csv(csv_path, evalset)
    yaml_path.write_text(workcell_yaml(evalset, csv_path.name, settings, command), "utf-8")
    print(f"wrote {csv_path} and {yaml_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
