"""Tuning knobs of the built-in prediction methods (``prediction.options`` in the workcell).

Each method is a registered ``predictor`` type whose ``Settings`` are declared here, one
class per method: every option has its default, type, range and a one-line meaning, and
the workcell schema, the located errors of ``reachflow validate``, the values the
predictor reads and the tables in docs/prediction.md all come from that declaration.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Literal

from reachflow.settings import Settings, option


class PredictionOptionsError(ValueError):
    """A ``prediction.method`` is not installed, or its ``prediction.options`` are refused."""


class ThesisSettings(Settings):
    """The thesis method's options: RTG and the mixtures, as in thesis 4.3.1."""

    trajectories: int = option(
        20, minimum=1, maximum=500, description="RTG trajectories generated per demonstration."
    )
    components: int = option(
        5, minimum=1, maximum=50, description="Gaussian components per motion class."
    )
    delta: float = option(
        0.5,
        minimum=0.0,
        description="RTG bound Δ on DTW(X, X+δX), metres summed over the path.",
    )


class FusedSettings(Settings):
    """The fused method's options (docs/prediction.md says what each one measured)."""

    trajectories: int = option(
        20,
        minimum=1,
        maximum=500,
        description="RTG trajectories per (re)fit, shared among the kept reaches.",
    )
    components: int = option(
        6, minimum=1, maximum=50, description="Gaussian components per motion class."
    )
    resample_points: int = option(
        24,
        minimum=4,
        maximum=200,
        description="Demonstrations are resampled to this many points, evenly in time.",
    )
    delta: float = option(
        0.6,
        minimum=0.0,
        description="RTG bound Δ on DTW(X, X+δX) over the resampled path, metres summed.",
    )
    jitter_m: float = option(
        0.04,
        minimum=0.0,
        maximum=0.5,
        description=(
            "Blur std added to every mixture covariance (squared) before the operator's "
            "reach-to-reach variation is known, and the most it may be after."
        ),
    )
    blur_per_deviation: float = option(
        1.5,
        minimum=0.0,
        maximum=10.0,
        description=(
            "Once motions repeat, a class's blur is this times the operator's measured "
            "reach-to-reach deviation (relative to length) times the class's length, "
            "within [blur_floor_m, jitter_m]; 0: always jitter_m."
        ),
    )
    blur_floor_m: float = option(
        0.01,
        minimum=0.0,
        maximum=0.5,
        description="The least blur a measured variation gives (sensor noise, smoothing).",
    )
    height_scale: float = option(
        1.0,
        minimum=0.0,
        maximum=10.0,
        description="Height is scaled by this in the mixtures (lift varies between reaches).",
    )
    anchor_start: float = option(
        1.0,
        minimum=0.0,
        maximum=1.0,
        description="Move each class's path to start where this reach started (1) or not (0).",
    )
    history: int = option(
        5,
        minimum=1,
        maximum=50,
        description="Latest reaches of a class kept and refitted (adaptation).",
    )
    adapt: bool = option(True, description="Refit a known class with later completed reaches.")
    adapt_every: int = option(
        10,
        minimum=1,
        maximum=1000,
        description="Once a class has `history` reaches, refit it every this many reaches "
        "(1: every reach).",
    )
    gmm_weight: float = option(
        0.5, minimum=0.0, description="Weight of the mixture log-likelihood evidence."
    )
    gmm_cap: float = option(
        4.0,
        minimum=0.0,
        description="Largest per-sample log-likelihood deficit one sample can add (outliers).",
    )
    shape_weight: float = option(
        0.2,
        minimum=0.0,
        description="Weight of the evidence from the reach shape pooled over all classes "
        "(progress, lateral offset and height relative to start and target).",
    )
    stop_weight: float = option(
        1.5,
        minimum=0.0,
        description="Weight of the kinematic evidence: where the braking hand will stop "
        "(a minimum-jerk profile fitted to its distance covered, speed and deceleration) "
        "against each area's centre; 0: off.",
    )
    heading_weight: float = option(
        2.0, minimum=0.0, description="Weight κ of the heading evidence κ·(cos θ - 1)."
    )
    heading_arc: bool = option(
        True, description="Heading expects the hand on an arc from the reach's start to the area."
    )
    heading_anchor: float = option(
        0.0,
        minimum=0.0,
        maximum=1.0,
        description="Without heading_arc: the velocity is compared with the direction to "
        "each area from the reach's start (0), the hand (1), or a point between.",
    )
    heading_window_s: float = option(
        0.15, minimum=0.02, maximum=2.0, description="Span of the velocity estimate, seconds."
    )
    heading_velocity: Literal["window", "kalman"] = option(
        "kalman",
        description="Velocity the heading evidence and the evidence weight use: window (a "
        "least-squares line over heading_window_s) or kalman (the hand-state estimator's, "
        "no window lag). Either way the estimator runs and gives eta_s.",
    )
    state_jitter_m: float = option(
        0.004,
        exclusive_minimum=0.0,
        maximum=0.1,
        description="Hand-state estimator: the sensor's position noise, std per axis.",
    )
    state_jerk_mps3: float = option(
        5.0,
        exclusive_minimum=0.0,
        maximum=1000.0,
        description="Hand-state estimator: white-jerk density of the constant-acceleration "
        "model (higher follows faster, noisier).",
    )
    min_speed_mps: float = option(
        0.15, minimum=0.0, description="No heading evidence below this hand speed."
    )
    half_life_s: float = option(
        0.3, minimum=0.01, maximum=10.0, description="Evidence forgetting: half-life in seconds."
    )
    evidence_step_m: float = option(
        0.02,
        minimum=0.0,
        description="Evidence per sample is scaled by the distance the hand moved over this; "
        "0: scaled by time instead (see reference_rate_hz).",
    )
    reference_rate_hz: float = option(
        30.0,
        minimum=1.0,
        maximum=1000.0,
        description="With evidence_step_m 0: evidence per sample is scaled by dt·rate (per "
        "time).",
    )
    outlier_m: float = option(
        0.10,
        minimum=0.0,
        description="A sample this far from the constant-velocity guess is an outlier and "
        "ignored.",
    )
    margin: float = option(
        0.9, minimum=0.5, maximum=1.0, description="Name an area when its probability reaches this."
    )
    release: float = option(
        0.6,
        minimum=0.0,
        maximum=1.0,
        description="Withdraw a named area when its probability falls below this.",
    )
    depart_m: float = option(
        0.04,
        minimum=0.0,
        maximum=0.5,
        description="A reach starts when the hand has moved this far from where it rested in "
        "the origin, before it leaves the area, and may be predicted from then on; 0: a reach "
        "starts when the hand leaves the area (the thesis).",
    )
    depart_onset: bool = option(
        False,
        description="A reach also starts inside the origin once the hand-state estimator "
        "sees the hand set off (1.5 cm from its rest point, faster than 0.15 m/s), before "
        "it is depart_m out: the lead on areas smaller than depart_m.",
    )
    min_distance_scale: float = option(
        0.25,
        minimum=0.0,
        maximum=1.0,
        description="The tracker's distance gate (tracking.min_distance_m) is scaled by this "
        "for this method: the margin, not the distance travelled, keeps an early call from "
        "being wrong (docs/prediction.md, the gate).",
    )
    prior_weight: float = option(
        1.0,
        minimum=0.0,
        maximum=10.0,
        description="Weight of the transition prior learnt online from the operator's own "
        "sequence of areas (log of how often each area followed this origin) in the "
        "calibrated probabilities; 0: off.",
    )
    prior_cap: float = option(
        1.5,
        minimum=0.0,
        maximum=10.0,
        description="Most log-odds the transition prior may add for one area over another: "
        "below the margin's, so the prior alone never names an area.",
    )
    prior_decides: bool = option(
        True,
        description="The transition prior also enters the margin decision (the named "
        "target), not only the calibrated probabilities.",
    )
    belief_cap: float = option(
        1.0,
        minimum=0.0,
        maximum=10.0,
        description="Log-odds the task supervisor's belief (a TargetBelief, e.g. the "
        "quality-control task's: which slots hold a product) takes from an area it does "
        "not expect, in the decision and the probabilities; capped so that a wrong belief "
        "delays a call rather than prevents it. 0: the belief is ignored.",
    )
    temperature: float = option(
        1.0,
        exclusive_minimum=0.0,
        maximum=100.0,
        description="The per-area `probabilities` a prediction event carries are the "
        "softmax of the evidence (plus the prior) divided by this; chosen by the per-sample "
        "Brier score (docs/prediction.md).",
    )
    novel_targets: bool = option(
        True,
        description="Also consider areas with no learnt class from the origin (heading "
        "evidence plus a flat mixture likelihood): the first reach of a pair can be "
        "called, and a learnt class is not named just because it is the only one.",
    )
    novel_log_density: float = option(
        -2.0, description="Per-sample log density of the 'unlearnt motion' hypothesis."
    )

    def problems(self) -> Iterator[str]:
        if self.release > self.margin:
            yield (
                f"release: must not exceed margin ({self.release} > {self.margin}); lower "
                "release or raise margin"
            )
