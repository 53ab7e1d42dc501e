"""What the tracker sees of a prediction method: the Predictor interface and its Decision.

The tracker owns the reach segmentation (areas, TTL, motion timeout, MIN_DIST); a
predictor only turns the samples of one reach into a decision, and learns from the
completed motions the tracker hands it.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np

from reachflow.components import Component
from reachflow.settings import Settings

if TYPE_CHECKING:
    from reachflow.geometry import Area
    from reachflow.prediction.library import MotionClass, MotionLibrary
    from reachflow.services import TargetBelief


@dataclass(frozen=True)
class Decision:
    """Where the predictor thinks the hand is going.

    ``target`` is an area name, or None for "undecided" (withdraw any earlier call).
    ``scores`` maps each scored area to a probability; they sum to 1 over the scored
    areas, and the dict is empty when nothing could be scored. ``eta_s``: when the hand
    should arrive, for a dispatcher that must know whether a stop still helps.
    """

    target: str | None
    scores: dict[str, float] = field(default_factory=dict)
    eta_s: float | None = None
    """Estimated seconds until the hand enters ``target`` (None: undecided, or a method
    without a hand-state estimate, or the hand not closing in)."""
    probabilities: dict[str, float] | None = None
    """Calibrated probability per scored area, for a dispatcher that pauses on
    P(robot's area) >= a threshold; None: the method has only ``scores``."""


UNDECIDED = Decision(None, {})


@dataclass(frozen=True, eq=False)
class LearningJob:
    """One completed motion's learning, split where it gets expensive.

    The predictor plans it on the sample thread (cheap: clean the reach, decide whether
    a fit is due, update its own bookkeeping) and says whether it adds a class, which the
    ``motion`` event reports at once. ``fit`` is the expensive rest (RTG and the mixture
    fit): pure, touching neither the predictor nor its library, so the run's learner
    (``reachflow.learner``) can call it beside the sample path and install the class it
    returns at a defined point of it. A ``fit`` that pickles (a ``functools.partial`` of
    a module-level function over arrays and plain values, as the built-in methods give)
    runs in the learner's child process, off the sample thread's GIL; any other callable
    runs on the learner's thread. None: nothing left to fit.
    """

    origin: str
    target: str
    new_class: bool
    """True iff the job adds a class the library did not have."""
    fit: Callable[[], MotionClass] | None = None


def learn_now(
    predictor: Predictor, origin: str, target: str, times: np.ndarray, positions: np.ndarray
) -> bool:
    """Plan and fit a motion at once, installing the class: ``Predictor.learn`` for a
    method that splits its learning (a script or a test that wants the library updated
    before the next line)."""
    job = predictor.learning_job(origin, target, times, positions)
    if job.fit is not None:
        predictor.library.put(job.fit())
    return job.new_class


class SampleWindow(Protocol):
    """The tracker's time-to-live buffer of valid samples, oldest first, current included."""

    def times(self) -> np.ndarray:
        """(N,) sample times in seconds."""
        ...

    def positions(self) -> np.ndarray:
        """(N, 3) positions in metres, workcell frame."""
        ...


class Predictor(Component, ABC):
    """A prediction method bound to a motion library.

    A method is a component type of kind ``predictor``, registered through the
    ``reachflow_component_types`` hook like any other type: ``type_name`` is the
    ``prediction.method`` that names it, ``Settings`` declares its
    ``prediction.options``. Unlike the other kinds it is not built from a block with a
    context: :func:`reachflow.prediction.make_predictor` builds it from the workcell's
    ``prediction:`` with the library and the areas, and it has no lifecycle to open.

    Call order per reach: ``begin_reach`` once when the hand leaves an area (or, with
    ``departure_m``, when it sets off inside it), ``update`` for every valid sample of the
    reach, ``end_reach`` when it enters an area, the motion times out or a departure is
    called off; ``learning_job`` with every completed motion (whose default calls
    ``learn``).
    """

    kind = "predictor"
    feature_dims: ClassVar[int | None] = None
    """The dimension of the mixtures a library must hold for this method (None: any)."""

    def __init__(  # not Component's (options, context): see the class docstring
        self,
        library: MotionLibrary,
        areas: Mapping[str, Area],
        options: Settings | Mapping[str, Any] | None = None,
        *,
        seed: int = 0,
        learning: bool = True,
    ) -> None:
        if not isinstance(options, type(self).Settings):
            options = type(self).Settings.from_options(options)  # raises SettingsError
        self.settings = options
        """The ``prediction.options``, checked, defaults filled."""
        self.library = library
        self.areas = dict(areas)
        self.seed = int(seed)
        self.learning = learning
        """False for ``learn: frozen``: the library is used but never changed."""
        self.belief: TargetBelief | None = None
        """The task supervisor's expectation of the next target (:meth:`use_belief`)."""

    def use_belief(self, belief: TargetBelief | None) -> None:
        """The run gives the method the :class:`~reachflow.services.TargetBelief` of its
        task, when the task provides one, before the first reach. A method reads it
        (``belief.target_weights()``) when a reach begins, or ignores it, as the
        ``thesis`` reference does."""
        self.belief = belief

    @property
    def method(self) -> str:
        """The ``prediction.method`` this predictor implements."""
        return self.type_name

    @property
    def departure_m(self) -> float | None:
        """How far the hand must move from where it rested inside an area before a reach
        starts there (predicted before the hand leaves); None: a reach starts when the hand
        leaves the area, as in the thesis."""
        return None

    @property
    def departure_onset(self) -> bool:
        """With ``departure_m``: a reach also starts once the hand-state estimator sees
        the hand set off from its rest point (its motion onset), before it is
        ``departure_m`` out."""
        return False

    @property
    def min_distance_scale(self) -> float:
        """The tracker's distance gate (``tracking.min_distance_m``) is scaled by this for
        the method: 1 (the thesis' MIN_DIST) unless the method's own margin makes early
        calls safe."""
        return 1.0

    def eta_to(self, area: str) -> float | None:
        """Estimated seconds until the hand enters ``area`` during the current reach (0
        inside it), or None: no estimate (the default, for a method without a hand-state
        estimator), no reach, or the hand not closing in. The tracker asks it for every
        area a dispatcher holds at ``reactions.pause_probability``, when it reports them,
        not on every sample."""
        return None

    @abstractmethod
    def begin_reach(self, origin: str | None, t: float, position: np.ndarray) -> None:
        """A reach from ``origin`` (None: unknown) starts at ``position``: the hand's last
        sample inside the area it just left, or (``departure_m``) where it rested there."""

    @abstractmethod
    def update(self, t: float, position: np.ndarray, window: SampleWindow) -> Decision:
        """One valid sample between areas; return the current decision."""

    @abstractmethod
    def end_reach(self) -> None:
        """The hand entered an area, or the motion timed out: forget the reach."""

    def knows(self, origin: str, target: str) -> bool:
        """Whether the library has a class for the motion ``origin`` -> ``target``."""
        return self.library.get(origin, target) is not None

    @abstractmethod
    def learn(self, origin: str, target: str, times: np.ndarray, positions: np.ndarray) -> bool:
        """A completed motion; True iff it added a new class to the library."""

    def library_scope(self, origin: str | None) -> str | None:
        """Whose mixtures a reach from ``origin`` reads from the library: the classes
        starting at the returned area, or every class (None, the default). A replay
        waits, when a reach begins, for the fits of those classes only."""
        return None

    def learning_job(
        self, origin: str, target: str, times: np.ndarray, positions: np.ndarray
    ) -> LearningJob:
        """A completed motion as a :class:`LearningJob`: what a run calls.

        A method whose learning is expensive overrides this so that the fit runs beside
        the sample path; it must then count a motion it planned, but whose class is not
        installed yet, as known. This default learns at once, on the sample thread
        (``learn``), for a method that learns cheaply or not at all.
        """
        return LearningJob(origin, target, self.learn(origin, target, times, positions))


def probabilities(log_scores: np.ndarray) -> np.ndarray:
    """Softmax of log-scores, stable for very large magnitudes."""
    log_scores = np.asarray(log_scores, dtype=float)
    if log_scores.size == 0:
        return log_scores
    shifted = np.exp(log_scores - log_scores.max())
    return shifted / shifted.sum()


def scores_by_area(names: list[str], probs: np.ndarray) -> dict[str, float]:
    """Sum the probabilities of entries naming the same area into an ``area -> p`` dict."""
    out: dict[str, float] = {}
    for name, p in zip(names, probs, strict=True):
        out[name] = out.get(name, 0.0) + float(p)
    return {name: (0.0 if math.isnan(p) else p) for name, p in out.items()}
