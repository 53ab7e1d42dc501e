"""Measure a real wrist sensor's noise from the human-assembly recordings.

    .venv/bin/python tools/sensor_noise_fit.py ../shared/data/human-assembly

RealSense D415 + OpenPose, two people, 20 trials (``tools/human_assembly.py``). Prints,
per person and pooled, as plain tables:

1. the frame rate (the files have none): minimum-jerk durations of the reaches between
   dwells, against human reaching durations (0.4-1 s);
2. jitter at rest per camera axis (x across the image, y down, z depth) and against the
   distance from the camera, from still stretches with their slow drift removed;
3. its spectrum: autocorrelation at lags 1-5, the AR(1) coefficient, the power in four
   frequency bands against white noise and against the fitted AR(1);
4. dropouts (rows without a wrist) and their run lengths;
5. gross errors (:func:`human_assembly.gross_errors`: the keypoint on the background, on
   a fixed spot or elsewhere): rate, run lengths, size, direction (along the camera ray
   or across it);
6. left/right wrist swaps, and samples repeated exactly;
7. the parameters a simulated sensor should use.

docs/sensor-noise.md explains the method and discusses the figures. The output depends
only on the data: no randomness except a fixed-seed reference for the estimator's bias.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import human_assembly as ha

SIDES = ("right", "left")
AXES = ("x", "y", "z(depth)")
STILL_M_PER_FRAME = 0.0015
"""Still: smoothed speed below 1.5 mm per frame (4.5 cm/s at 30 Hz), over 9 frames
averaged, speed over 6 frames; thresholds in frames, so the rate estimate does not
depend on the rate it estimates."""
WINDOW = 45
"""Frames of one jitter window (1.5 s at 30 Hz): long enough for the autocorrelation,
short enough that the hand's slow drift is nearly linear and removed by a line."""
REACH_NORM_S = (0.4, 1.0)
"""Durations of table-top reaches in people (the brief's norm; short precise placements
sit at its top)."""
PEAK_NORM_MPS = (0.5, 1.5)
"""Peak wrist speeds of table-top reaches of a few tens of centimetres."""
D415_RATES = (6, 15, 30, 60, 90)
"""Frame rates the D415 streams at."""
DEPTH_BINS = (0.0, 0.55, 0.65, 0.75, 2.0)
BANDS = 4
LAGS = 5


# ---------------------------------------------------------------------- tracks


@dataclass
class Track:
    """One wrist of one trial, in the camera frame; ``errors`` marks gross errors."""

    trial: ha.Trial
    side: str
    points: np.ndarray
    errors: np.ndarray

    @property
    def clean(self) -> np.ndarray:
        out = self.points.copy()
        out[self.errors] = np.nan
        return out


def tracks(trials: Iterable[ha.Trial]) -> list[Track]:
    out = []
    for trial in trials:
        for side in SIDES:
            if trial.usable(side):
                points = trial.wrist(side)
                out.append(Track(trial, side, points, ha.gross_errors(points)))
    return out


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, length) of every run of True."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    return [(int(a), int(b - a)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def still(track: Track) -> list[tuple[int, int]]:
    return ha.still_runs(track.clean, 9, 6, STILL_M_PER_FRAME, WINDOW)


# ---------------------------------------------------------------------- frame rate


def min_jerk(tau: np.ndarray) -> np.ndarray:
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


@dataclass(frozen=True)
class Reach:
    distance_m: float
    frames: float
    """Minimum-jerk duration fitted to the reach, frames."""
    rms: float
    """Fit residual, as a share of the distance."""
    peak_m_per_frame: float
    """Largest smoothed speed during the reach."""


def reaches(track: Track, min_distance_m: float = 0.05) -> list[Reach]:
    """Moves between consecutive dwells (still 9+ frames) at least ``min_distance_m``
    apart, each fitted with a minimum-jerk profile along the line between them.

    The fit gives a duration that does not depend on where a speed threshold cuts the
    slow start and end of the move, and its shape check (peak speed x duration /
    distance = 1.875 for a minimum-jerk move) says whether the move is one reach.
    """
    points = track.clean
    dwells = ha.still_runs(points, 9, 6, STILL_M_PER_FRAME, 9)
    smooth = ha.moving_average(points, 9)
    speed = np.full(len(points), np.nan)
    speed[3:-3] = np.linalg.norm(smooth[6:] - smooth[:-6], axis=1) / 6
    out = []
    for (a0, a1), (b0, b1) in itertools.pairwise(dwells):
        if b0 - a1 > 90:
            continue
        start = np.nanmedian(points[max(a0, a1 - 8) : a1 + 1], axis=0)
        end = np.nanmedian(points[b0 : min(b1, b0 + 8) + 1], axis=0)
        distance = float(np.linalg.norm(end - start))
        lo, hi = max(a0, a1 - 8), min(b1, b0 + 8)
        window = points[lo : hi + 1]
        ok = ha.valid(window)
        if distance < min_distance_m or ok.mean() < 0.9:
            continue
        frame = np.arange(lo, hi + 1)[ok]
        progress = (window[ok] - start) @ ((end - start) / distance) / distance
        best = (np.inf, 0.0)
        for n in np.arange(3.0, 150.5, 0.5):  # grid search: duration n, start k0 (frames)
            k0 = np.arange(lo - n, hi + 0.01, 0.5)[:, None]
            err = np.mean((progress[None, :] - min_jerk((frame[None, :] - k0) / n)) ** 2, axis=1)
            if err.min() < best[0]:
                best = (float(err.min()), float(n))
        out.append(Reach(distance, best[1], float(np.sqrt(best[0])),
                         float(np.nanmax(speed[a1 : b0 + 1]))))
    return out


def frame_rate_table(groups: dict[str, list[Track]]) -> list[str]:
    lines = ["1. FRAME RATE from reaches between dwells (minimum-jerk fit, residual < 6 %)"]
    lines.append(f"  {'set':<6}{'reaches':>8}{'dist cm':>9}{'dur fr':>8}{'shape':>7}"
                 f"{'peak mm/fr':>11}   rate for median in 0.4-1.0 s   best-fit rate")
    rates = np.array([10, 15, 20, 25, 30, 35, 40, 45, 50, 60, 90])
    for name, group in groups.items():
        fits = [r for t in group for r in reaches(t) if r.rms < 0.06]
        if not fits:
            continue
        n = np.array([r.frames for r in fits])
        d = np.array([r.distance_m for r in fits])
        peak = np.array([r.peak_m_per_frame for r in fits])
        shape = float(np.median(peak * n / d))
        med = float(np.median(n))
        share = [float(np.mean((n / f >= REACH_NORM_S[0]) & (n / f <= REACH_NORM_S[1])))
                 for f in rates]
        best = rates[int(np.argmax(share))]
        lines.append(
            f"  {name:<6}{len(fits):>8}{100 * np.median(d):>9.1f}{med:>8.1f}{shape:>7.2f}"
            f"{1000 * np.median(peak):>11.2f}   {med / REACH_NORM_S[1]:>5.1f}-"
            f"{med / REACH_NORM_S[0]:<5.1f} Hz (mid {med / 0.7:.0f} Hz)"
            f"       {best} Hz ({max(share):.0%} in norm)"
        )
        if name == "all":
            lines.append("  share of reaches lasting 0.4-1.0 s at each rate: " + ", ".join(
                f"{f} Hz {s:.0%}" for f, s in zip(rates, share, strict=True)))
            lines.append(
                f"  peak speed at 30 Hz: median {30 * np.median(peak):.2f} m/s (norm for longer "
                f"reaches {PEAK_NORM_MPS[0]}-{PEAK_NORM_MPS[1]} m/s would need "
                f"{PEAK_NORM_MPS[0] / np.median(peak):.0f}-{PEAK_NORM_MPS[1] / np.median(peak):.0f}"
                " Hz: these reaches are short placements)"
            )
    lines.append(f"  D415 stream rates: {', '.join(map(str, D415_RATES))} fps; adopted: "
                 f"{ha.FRAME_RATE_HZ:g} Hz")
    return lines


# ---------------------------------------------------------------------- jitter


def jitter_windows(group: list[Track]) -> tuple[np.ndarray, np.ndarray]:
    """(windows, WINDOW, 3) residuals after a straight line per axis, and each window's
    mean depth: consecutive non-overlapping windows inside still spells."""
    residuals, depth = [], []
    k = np.arange(WINDOW)
    for track in group:
        points = track.clean
        for first, last in still(track):
            for start in range(first, last + 2 - WINDOW, WINDOW):
                w = points[start : start + WINDOW]
                if not ha.valid(w).all():
                    continue
                fit = np.stack([np.polyval(np.polyfit(k, w[:, j], 1), k) for j in range(3)], 1)
                residuals.append(w - fit)
                depth.append(float(w[:, 2].mean()))
    return np.array(residuals).reshape(-1, WINDOW, 3), np.array(depth)


def acf(residuals: np.ndarray, lag: int) -> np.ndarray:
    """Pooled autocorrelation per axis at ``lag``."""
    num = np.sum(residuals[:, lag:] * residuals[:, :-lag], axis=(0, 1))
    return num / np.sum(residuals * residuals, axis=(0, 1))


def detrend_bias(count: int) -> np.ndarray:
    """ACF at lags 1..LAGS that white noise shows through the same windows and detrending
    (fixed seed): the estimator's bias, added back to the measured values."""
    rng = np.random.default_rng(0)
    noise = rng.normal(size=(max(count, 200), WINDOW, 3))
    k = np.arange(WINDOW)
    design = np.stack([k, np.ones(WINDOW)], axis=1)
    hat = design @ np.linalg.pinv(design)
    resid = noise - np.einsum("ij,wjk->wik", hat, noise)
    return np.array([acf(resid, lag).mean() for lag in range(1, LAGS + 1)])


def band_power(residuals: np.ndarray) -> np.ndarray:
    """Share of the variance in each of BANDS equal bands from 0 to Nyquist, per axis
    (white noise: 1/BANDS each). Hann-windowed periodograms averaged over windows."""
    taper = np.hanning(WINDOW)[None, :, None]
    spectrum = np.mean(np.abs(np.fft.rfft(residuals * taper, axis=1)) ** 2, axis=0)[1:]
    edges = np.linspace(0, len(spectrum), BANDS + 1).round().astype(int)
    power = np.array([spectrum[a:b].sum(axis=0) for a, b in itertools.pairwise(edges)])
    return power / power.sum(axis=0)


def ar1_band_power(phi: float) -> np.ndarray:
    w = np.linspace(0, np.pi, 2001)[1:]
    density = 1.0 / (1 - 2 * phi * np.cos(w) + phi**2)
    edges = np.linspace(0, len(w), BANDS + 1).round().astype(int)
    power = np.array([density[a:b].sum() for a, b in itertools.pairwise(edges)])
    return power / power.sum()


@dataclass
class JitterFit:
    windows: int = 0
    std: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    acf: np.ndarray = field(default_factory=lambda: np.full((LAGS, 3), np.nan))
    bands: np.ndarray = field(default_factory=lambda: np.full((BANDS, 3), np.nan))
    by_depth: list[tuple[str, int, np.ndarray]] = field(default_factory=list)

    @property
    def phi(self) -> float:
        return float(np.mean(self.acf[0]))

    @property
    def two_part(self) -> tuple[float, float]:
        """(a, rho) of white noise plus an AR(1) part: acf(k) = a·rho^k for k >= 1, where
        ``a`` is the AR part's share of the variance. Least squares over lags 1..LAGS on a
        grid (deterministic). One AR(1) makes acf(2) = acf(1)^2; the data decay slower."""
        lags = np.arange(1, LAGS + 1)
        target = self.acf.mean(axis=1)
        best = (np.inf, 0.0, 0.0)
        for rho in np.arange(0.0, 0.991, 0.01):
            shape = rho**lags
            a = float(np.clip(target @ shape / max(shape @ shape, 1e-12), 0.0, 1.0))
            err = float(np.sum((target - a * shape) ** 2))
            if err < best[0]:
                best = (err, a, float(rho))
        return best[1], best[2]

    @property
    def sigma(self) -> float:
        """Per-axis std, RMS over the three axes."""
        return float(np.sqrt(np.mean(self.std**2)))


def fit_jitter(group: list[Track]) -> JitterFit:
    residuals, depth = jitter_windows(group)
    if len(residuals) == 0:
        return JitterFit()
    dof = WINDOW / (WINDOW - 2)  # two parameters of the line removed per window
    std = np.sqrt(np.mean(residuals**2, axis=(0, 1)) * dof)
    bias = detrend_bias(len(residuals))
    lags = np.array([acf(residuals, lag) - bias[lag - 1] for lag in range(1, LAGS + 1)])
    by_depth = []
    for lo, hi in itertools.pairwise(DEPTH_BINS):
        sel = (depth >= lo) & (depth < hi)
        if sel.sum():
            s = np.sqrt(np.mean(residuals[sel] ** 2, axis=(0, 1)) * dof)
            by_depth.append((f"{lo:.2f}-{hi:.2f} m", int(sel.sum()), s))
    return JitterFit(len(residuals), std, lags, band_power(residuals), by_depth)


def jitter_tables(fits: dict[str, JitterFit]) -> list[str]:
    lines = ["2. JITTER AT REST (still 1.5-s windows, a line removed per axis), std in mm"]
    lines.append(f"  {'set':<6}{'windows':>8}" + "".join(f"{a:>10}" for a in AXES) + f"{'rms':>8}")
    for name, f in fits.items():
        lines.append(f"  {name:<6}{f.windows:>8}" + "".join(f"{1000 * v:>10.2f}" for v in f.std)
                     + f"{1000 * f.sigma:>8.2f}")
    lines.append("  against distance from the camera (all):")
    for label, count, s in fits["all"].by_depth:
        lines.append(f"    depth {label:<12}{count:>5} windows" +
                     "".join(f"{1000 * v:>8.2f}" for v in s) + "  (x, y, z mm)")
    lines.append("3. SPECTRUM: autocorrelation (bias of the windowing removed), per axis x/y/z")
    for name, f in fits.items():
        acfs = "  ".join(f"lag{k + 1} " + "/".join(f"{v:+.2f}" for v in f.acf[k])
                         for k in range(LAGS))
        lines.append(f"  {name:<6}{acfs}")
    lines.append(f"  AR(1) phi (lag-1, mean over axes) and band power, 4 bands 0-Nyquist "
                 f"(white = {1 / BANDS:.2f} each):")
    for name, f in fits.items():
        measured = " ".join(f"{v:.2f}" for v in f.bands.mean(axis=1))
        model = " ".join(f"{v:.2f}" for v in ar1_band_power(f.phi))
        lines.append(f"  {name:<6}phi {f.phi:+.2f}  innovation std "
                     f"{1000 * f.sigma * np.sqrt(1 - f.phi**2):.2f} mm   measured {measured}"
                     f"   AR(1) {model}")
    lines.append("  white + AR(1) (acf(k) = a·rho^k fitted to lags 1-5): std of each part, mm")
    for name, f in fits.items():
        a, rho = f.two_part
        tau = -1 / np.log(rho) / ha.FRAME_RATE_HZ if 0 < rho < 1 else 0.0
        lines.append(f"  {name:<6}a {a:.2f}  rho {rho:.2f}  white "
                     f"{1000 * f.sigma * np.sqrt(1 - a):.2f}  correlated "
                     f"{1000 * f.sigma * np.sqrt(a):.2f}  (time constant {tau:.2f} s)")
    return lines


# ---------------------------------------------------------------------- dropouts, errors


def histogram(lengths: list[int], edges: tuple[int, ...]) -> str:
    parts = []
    for lo, hi in zip(edges, (*edges[1:], 10**9), strict=False):
        n = sum(lo <= v < hi for v in lengths)
        label = f"{lo}" if hi == lo + 1 else (f"{lo}+" if hi == 10**9 else f"{lo}-{hi - 1}")
        parts.append(f"{label}: {n}")
    return ", ".join(parts)


RUN_EDGES = (1, 2, 3, 6, 16, 46)


def interpolated(points: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The kept track linearly interpolated over every frame (per axis)."""
    k = np.flatnonzero(keep)
    frames = np.arange(len(points))
    return np.stack([np.interp(frames, k, points[k, j]) for j in range(3)], axis=1)


@dataclass
class ErrorFit:
    samples: int = 0
    lost: int = 0
    lost_runs: list[int] = field(default_factory=list)
    errors: int = 0
    error_runs: list[int] = field(default_factory=list)
    sizes: list[float] = field(default_factory=list)
    along: list[float] = field(default_factory=list)
    """Signed component along the camera ray, as a share of the size (+: away)."""
    stuck_runs: int = 0
    repeats: int = 0
    swaps: int = 0
    near_other: int = 0


def fit_errors(group: list[Track]) -> ErrorFit:
    f = ErrorFit()
    by_trial: dict[tuple[int, int, int], dict[str, Track]] = {}
    for t in group:
        by_trial.setdefault((t.trial.task, t.trial.human, t.trial.trial), {})[t.side] = t
    for track in group:
        p, e = track.points, track.errors
        ok = ha.valid(p)
        f.samples += len(p)
        f.lost += int((~ok).sum())
        f.lost_runs += [n for _, n in runs(~ok)]
        f.errors += int(e.sum())
        keep = ok & ~e
        track_runs = runs(e)
        f.error_runs += [n for _, n in track_runs]
        if keep.sum() >= 2 and e.any():
            base = interpolated(p, keep)
            d = p[e] - base[e]
            size = np.linalg.norm(d, axis=1)
            ray = base[e] / np.linalg.norm(base[e], axis=1, keepdims=True)
            f.sizes += size.tolist()
            f.along += (np.sum(d * ray, axis=1) / np.maximum(size, 1e-9)).tolist()
        for first, n in track_runs:
            if n >= 3 and np.max(np.std(p[first : first + n], axis=0)) < 0.003:
                f.stuck_runs += 1
        same = np.all(np.diff(p, axis=0) == 0, axis=1)
        f.repeats += int(same.sum())
        other = by_trial[(track.trial.task, track.trial.human, track.trial.trial)].get(
            "left" if track.side == "right" else "right")
        if other is not None:
            near = np.linalg.norm(p - other.points, axis=1) < 0.04
            f.near_other += int(near.sum())
            f.swaps += int((e & near).sum())
    return f


def error_tables(fits: dict[str, ErrorFit]) -> list[str]:
    lines = ["4. DROPOUTS (rows without this wrist)"]
    for name, f in fits.items():
        lines.append(f"  {name:<6}{f.lost:>6} of {f.samples} samples ({f.lost / f.samples:.3%}),"
                     f" runs: {histogram(f.lost_runs, RUN_EDGES) if f.lost_runs else 'none'}")
    lines.append("5. GROSS ERRORS (keypoint off the wrist: samples no plausible track passes)")
    lines.append(f"  {'set':<6}{'samples':>9}{'share':>8}{'events':>8}{'/min@30Hz':>10}"
                 f"{'size cm p50/p90/max':>22}{'along ray':>11}{'away':>7}{'stuck':>7}")
    for name, f in fits.items():
        minutes = f.samples / ha.FRAME_RATE_HZ / 60
        if f.sizes:
            s = np.array(f.sizes) * 100
            along = np.array(f.along)
            sizes = f"{np.median(s):.1f}/{np.percentile(s, 90):.1f}/{s.max():.1f}"
            ray = f"{np.mean(np.abs(along) >= 0.8):.0%}"
            away = f"{np.mean(along >= 0.8):.0%}"
        else:
            sizes, ray, away = "-", "-", "-"
        lines.append(f"  {name:<6}{f.errors:>9}{f.errors / f.samples:>8.2%}"
                     f"{len(f.error_runs):>8}{len(f.error_runs) / minutes:>10.2f}{sizes:>22}"
                     f"{ray:>11}{away:>7}{f.stuck_runs:>7}")
    for name, f in fits.items():
        lines.append(f"  {name:<6}run lengths (frames): {histogram(f.error_runs, RUN_EDGES)}")
    lines.append("  'along ray': share of error samples displaced within 37 deg of the camera ray"
                 " (a depth jump); 'away': of those, away from the camera; 'stuck': runs of 3+"
                 " frames that hardly move (std < 3 mm: the keypoint on a fixed spot)")
    lines.append("6. SWAPS AND REPEATS")
    for name, f in fits.items():
        lines.append(f"  {name:<6}wrist within 4 cm of the other wrist: {f.near_other} samples,"
                     f" of them gross errors: {f.swaps}; sample identical to the previous one:"
                     f" {f.repeats} ({f.repeats / f.samples:.2%})")
    return lines


# ---------------------------------------------------------------------- the model


def model_table(jitter: JitterFit, errors: dict[str, ErrorFit]) -> list[str]:
    rate = ha.FRAME_RATE_HZ
    lines = ["7. FITTED SENSOR (pooled over both people; per person above)"]
    lines.append(f"  rate_hz            {rate:g}, regular (no timestamps: dropped frames would "
                 "not show)")
    lines.append(f"  jitter_m           {jitter.sigma:.4f} per axis (depth axis "
                 f"{jitter.std[2]:.4f}, lateral {jitter.std[0]:.4f}, vertical {jitter.std[1]:.4f})")
    lines.append(f"  jitter AR(1) phi   {jitter.phi:.2f} (innovation std "
                 f"{jitter.sigma * np.sqrt(1 - jitter.phi**2):.4f})")
    a, rho = jitter.two_part
    lines.append(f"  or white + AR(1)   white {jitter.sigma * np.sqrt(1 - a):.4f}, AR(1) rho "
                 f"{rho:.2f} with std {jitter.sigma * np.sqrt(a):.4f}")
    total = errors["all"]
    lines.append(f"  dropout fraction   {total.lost / total.samples:.5f} as recorded (the pose "
                 f"model always answers); {(total.lost + total.errors) / total.samples:.4f} with "
                 "gross errors gated out as lost")
    if total.error_runs:
        frames = np.array(total.error_runs)
        p50, p90 = np.percentile(frames, [50, 90])
        lines.append(f"  burst length       gated: mean {frames.mean():.1f} frames (geometric:"
                     f" ends with p = {1 / frames.mean():.2f} per frame), median {p50:.0f}, p90"
                     f" {p90:.0f}, max {frames.max()}: {1000 * p50 / rate:.0f} / "
                     f"{1000 * p90 / rate:.0f} / {1000 * frames.max() / rate:.0f} ms")
    for name in ("H1", "H2"):
        f = errors.get(name)
        if f is not None and f.sizes:
            s = np.array(f.sizes)
            lines.append(f"  outliers {name}        fraction {f.errors / f.samples:.4f}, events "
                         f"{len(f.error_runs) / (f.samples / rate / 60):.2f}/min, size "
                         f"{np.percentile(s, 10):.2f}-{np.percentile(s, 90):.2f} m (10-90 %)")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("data", type=Path, help="the human-assembly folder (TaskN/HumanM/...)")
    args = parser.parse_args(argv)
    all_tracks = tracks(ha.load_trials(args.data))
    groups = {
        "H1": [t for t in all_tracks if t.trial.human == 1],
        "H2": [t for t in all_tracks if t.trial.human == 2],
        "all": all_tracks,
    }
    print(f"{len(all_tracks)} wrist tracks, {sum(len(t.points) for t in all_tracks)} samples "
          f"(right wrist of Task3/Human2/trial2 left out: its arm was never found)")
    print()
    print("\n".join(frame_rate_table(groups)))
    print()
    jitter = {name: fit_jitter(group) for name, group in groups.items()}
    print("\n".join(jitter_tables(jitter)))
    print()
    errors = {name: fit_errors(group) for name, group in groups.items()}
    print("\n".join(error_tables(errors)))
    print()
    print("\n".join(model_table(jitter["all"], errors)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
