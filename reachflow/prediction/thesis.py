"""The thesis' prediction method, as written (thesis 4.3.1): the reference to beat.

Learning: RTG expands the single demonstration, a sample-count time index is appended
to every point, and one GMM is fitted per motion class; a known class is never
relearnt. Prediction: on every sample, the whole TTL window gets the time index
0..N-1, every class in the library is scored by the window's log-likelihood, and the
destination of the most likely class is the prediction. The class likelihoods are
normalised into probabilities for ``scores``.

``thesis-aligned`` is the same method with the window aligned to the departure: only the
samples since the hand left its area are scored, the time index counted from there. The
thesis' TTL window carries the dwell inside the origin into the scored window whenever
the TTL is longer than the reach, which shifts the sample-count index against the
learnt classes (they were learnt from departure-aligned reaches); docs/prediction.md
measures both, and claims against the thesis are made against the stronger.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from reachflow.prediction.base import (
    UNDECIDED,
    Decision,
    LearningJob,
    Predictor,
    SampleWindow,
    learn_now,
    probabilities,
    scores_by_area,
)
from reachflow.prediction.learning import class_rng, fit_class_mixture, rtg_points, time_indexed
from reachflow.prediction.library import MotionClass
from reachflow.prediction.options import ThesisSettings

THESIS_REG_COVAR = 1e-6
"""scikit-learn's default: the thesis used GaussianMixture as it comes."""


class ThesisPredictor(Predictor):
    type_name = "thesis"
    description = "The thesis' method as written (Fioravanço 2021, 4.3.1): the reference."
    Settings = ThesisSettings
    settings: ThesisSettings
    feature_dims = 4
    """x, y, z and the time index."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._planned: set[tuple[str, str]] = set()
        """Classes planned since the library was loaded (installed or still fitting)."""

    def begin_reach(self, origin: str | None, t: float, position: np.ndarray) -> None:
        """The thesis scores every class whatever the origin: nothing to prepare."""

    def end_reach(self) -> None:
        """Nothing carries over between reaches except the TTL window itself."""

    def update(self, t: float, position: np.ndarray, window: SampleWindow) -> Decision:
        return self._decide(np.asarray(window.positions(), dtype=float))

    def _decide(self, positions: np.ndarray) -> Decision:
        """Score ``positions`` (index 0 = the first) against every class; argmax wins."""
        classes = list(self.library)
        if not classes or positions.shape[0] == 0:
            return UNDECIDED
        features = time_indexed(positions[None])[0]
        log_likelihoods = np.array([c.mixture.total_log_likelihood(features) for c in classes])
        probs = probabilities(log_likelihoods)
        best = classes[int(np.argmax(log_likelihoods))]
        return Decision(best.target, scores_by_area([c.target for c in classes], probs))

    def knows(self, origin: str, target: str) -> bool:
        """Installed in the library, or planned and still being fitted."""
        return (origin, target) in self._planned or super().knows(origin, target)

    def learn(self, origin: str, target: str, times: np.ndarray, positions: np.ndarray) -> bool:
        return learn_now(self, origin, target, times, positions)

    def learning_job(
        self, origin: str, target: str, times: np.ndarray, positions: np.ndarray
    ) -> LearningJob:
        """A class never seen is planned here and fitted by the job (RTG, time index,
        GMM); a known class is never relearnt, as in the thesis."""
        if not self.learning or self.knows(origin, target):
            return LearningJob(origin, target, new_class=False)
        demo = np.asarray(positions, dtype=float)
        demo = demo[np.all(np.isfinite(demo), axis=1)]
        if demo.shape[0] < 2:
            return LearningJob(origin, target, new_class=False)
        self._planned.add((origin, target))
        settings = self.settings
        fit = functools.partial(
            fit_thesis_class,
            origin,
            target,
            demo,
            seed=self.seed,
            trajectories=settings.trajectories,
            delta=settings.delta,
            components=settings.components,
        )
        return LearningJob(origin, target, new_class=True, fit=fit)


def fit_thesis_class(
    origin: str,
    target: str,
    demo: np.ndarray,
    *,
    seed: int,
    trajectories: int,
    delta: float,
    components: int,
) -> MotionClass:
    """RTG, the time index and the mixture fit of one class: a pure function of arrays
    and plain values, so that the learner can run it in another process."""
    rng = class_rng(seed, origin, target, 0)
    sets = rtg_points([demo], trajectories, delta, rng, include_demonstrations=False)
    mixture = fit_class_mixture(
        [time_indexed(s) for s in sets],
        components,
        seed=seed,
        reg_covar=THESIS_REG_COVAR,
        init_along=None,
    )
    return MotionClass(origin, target, mixture, [demo], reaches=1)


class AlignedThesisPredictor(ThesisPredictor):
    """The thesis method scoring only the current reach: time index 0 at the departure.

    Learning is the thesis' (the tracker hands it the reach from the last sample inside
    the origin to the first inside the target, so its classes already start at index
    0 there); only the scored window differs. The reach's samples are kept here rather
    than cut out of the TTL buffer, so a TTL shorter than the reach does not truncate it.
    """

    type_name = "thesis-aligned"
    description = (
        "The thesis' method scoring only the samples since the hand left its area, time "
        "index counted from there: the stronger reference."
    )

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._reach: list[np.ndarray] = []

    def begin_reach(self, origin: str | None, t: float, position: np.ndarray) -> None:
        self._reach = [np.asarray(position, dtype=float)]

    def end_reach(self) -> None:
        self._reach = []

    def update(self, t: float, position: np.ndarray, window: SampleWindow) -> Decision:
        self._reach.append(np.asarray(position, dtype=float))
        return self._decide(np.asarray(self._reach))
