"""The thesis' quality-control supervisor (thesis 4.4, 5.4.5).

Products arrive at ``product_in`` without limit. Each quality-control (QC) station has an
in slot, where the robot puts a product for the operator, and an out slot, where the
operator puts it back once inspected. The robot, in order of preference:

1. takes a product from an occupied QC out slot to ``product_out`` (a finished task);
2. takes a product from ``product_in`` to the in slot of a station that is free (its in
   slot empty and the operator not inspecting one of its products);
3. when every station is busy, takes a product from ``product_in`` straight to
   ``product_out`` (a direct pass).

Operator signals are read from the event stream: the operator's hand *entering* the area
that ``critical_map`` gives for a station's ``in`` joint state while a product waits there
means the operator took it (the slot is free, the station is inspecting); entering the
area of the station's ``out`` joint state while inspecting, at least ``inspect_s`` after
taking it, means the operator placed it in the out slot. An entry is an ``area`` event
naming a new area (the one event the tracker emits for an entry).

**Redirecting** (``redirect: true``). Waiting at a slot the operator is in, or reaching
for, leaves the robot idle while other useful work is there to do. The task asks the
run's :class:`~reachflow.services.HoldView` which joint states the operator holds: hand
in the slot's area, a reach predicted to it, or its resume timer running. A pause for
lost hand data holds every job alike, so it is no reason to switch. Whenever the robot
is free it skips jobs whose next target is held and takes the first one that is not (a
collect whose out slot is held gives way to a fill or a direct pass, and is taken
later). A request whose first slot is held when it is issued ends at the waypoint before
that slot (a *decision point*), and the task chooses again there: a robot carrying a
product for a station whose in slot is still held takes it to another free station. When
every choice is held it keeps the first and the supervisor waits, as without
redirecting. When nothing is held, the requests are exactly those above. Without a hold
view (tests) or with ``redirect: false`` (the default) the task never asks. Redirecting
saves idle time and does not make reachflow a safety function: the supervisor's holds,
not the task's choice, keep the robot out of an area the operator is in.

The task provides :class:`~reachflow.services.TaskView`, so a simulated operator in the
same run (sensor ``pybullet-operator``) can read which slots hold a product, as a person
at the bench would see it; and :class:`~reachflow.services.TargetBelief`, what those
slots say about the operator's next reach, for the prediction method
(:meth:`QualityControlTask.target_weights`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from reachflow.builtins.tasks.references import route, unknown_name
from reachflow.components import ComponentContext, ComponentError, MotionRequest, Task
from reachflow.event_records import AreaEvent, EventRecord
from reachflow.services import HoldView, TargetBelief, TaskView
from reachflow.settings import Settings, option

_FILL, _COLLECT, _DIRECT = "fill", "collect", "direct"

HoldFn = Callable[[str | None], "str | None"]
"""``holds(joint_state)``: why the operator keeps the robot out of it now, or None."""


@dataclass
class Station:
    """One QC station's slots, as the supervisor believes them to be."""

    number: int
    in_state: str
    out_state: str
    in_area: str
    out_area: str
    inspect_s: float
    in_slot: bool = False
    """A product waits in the in slot for the operator."""
    inspecting_since: float | None = None
    """When the operator took the product out of the in slot; None when not inspecting."""
    out_slot: bool = False
    """An inspected product waits in the out slot for the robot."""

    @property
    def free(self) -> bool:
        return not self.in_slot and self.inspecting_since is None


class StationSlots(Settings):
    """One entry of the task's ``stations`` option: the joint states of its two slots."""

    in_state: str = option(key="in", description="Joint state of the station's in slot.")
    out_state: str = option(key="out", description="Joint state of the station's out slot.")
    inspect_s: float = option(
        0.0,
        minimum=0,
        description="Shortest inspection: reaching the out slot "
        "sooner after taking the product does not count as placing it.",
    )


@dataclass(frozen=True, eq=False)
class _Job:
    kind: str
    station: Station | None
    pick: str
    place: str

    def same_as(self, other: _Job) -> bool:
        return self.kind == other.kind and self.station is other.station

    def describe(self) -> str:
        where = f" station {self.station.number}" if self.station is not None else ""
        return f"{self.kind}{where}: {self.pick} -> {self.place}"


@dataclass(frozen=True)
class _Issued:
    """The request last handed to the supervisor, and what completing it means."""

    job: _Job
    waypoints: tuple[str, ...]
    approach: bool
    """True: the request stops at a decision point before the job's next slot."""
    carrying: bool
    """The robot holds the job's product once the request is done."""
    rest: tuple[str, ...] = ()
    """For an approach: the job's waypoints after the decision point, as first planned."""


class QualityControlTask(Task):
    """Feeds QC stations from ``product_in`` and clears their out slots to ``product_out``."""

    type_name = "quality-control"
    provides = (TaskView, TargetBelief)
    wants = (HoldView,)
    consumes = ("area",)
    description = (
        "The thesis' quality-control supervisor: products in → QC stations → products out, "
        "direct passes when the stations are busy, operator signals from reaches."
    )

    class Settings(Settings):
        product_in: str = option(description="Joint state where the robot picks new products.")
        product_out: str = option(
            description="Joint state where the robot delivers finished products."
        )
        stations: tuple[StationSlots, ...] = option(
            min_items=1,
            description="QC stations (two in the thesis); each slot's area comes from "
            "critical_map.",
        )
        home: str | None = option(
            None,
            description="Joint state the robot starts at (default: unknown; the first "
            "motion then starts at its pick location).",
        )
        redirect: bool = option(
            False,
            description="Choose another job instead of waiting for a slot the "
            "operator holds (see docs/robot.md); off by default, because more motion "
            "means more chances for a late prediction.",
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.stations: list[Station] = []
        self._product_in = ""
        self._product_out = ""
        self._location: str | None = None
        self._issued: _Issued | None = None
        self._hand_area: str | None = None
        self._tasks_completed = 0
        self._inspected = 0
        self._direct = 0
        self._redirects = 0
        self._carrying = False
        """The robot holds the product of the job whose approach it just completed."""

    # ------------------------------------------------------------------ set-up

    def open(self) -> None:
        workcell = self.context.workcell
        states = workcell.joint_states

        def joint_state(key: str, name: object) -> str:
            if not isinstance(name, str) or name not in states:
                raise ComponentError(unknown_name(key, name, "joint state", states))
            return name

        def slot_area(key: str, state: str) -> str:
            area = workcell.critical_map.get(state)
            if area is None:
                raise ComponentError(
                    f"{key}: joint state {state!r} has no area in critical_map; the operator's "
                    f"signals for this slot come from that area, so map it "
                    f"(critical_map: {{{state}: AREA}})"
                )
            return area

        settings = self.settings
        self._product_in = joint_state("product_in", settings.product_in)
        self._product_out = joint_state("product_out", settings.product_out)
        home = settings.home
        self._location = joint_state("home", home) if home is not None else None
        for i, spec in enumerate(settings.stations):
            key = f"stations[{i}]"
            in_state = joint_state(f"{key}.in", spec.in_state)
            out_state = joint_state(f"{key}.out", spec.out_state)
            self.stations.append(
                Station(
                    number=i + 1,
                    in_state=in_state,
                    out_state=out_state,
                    in_area=slot_area(f"{key}.in", in_state),
                    out_area=slot_area(f"{key}.out", out_state),
                    inspect_s=spec.inspect_s,
                )
            )

    # ------------------------------------------------------------------ robot side

    def next_motion(self, now: float) -> MotionRequest | None:
        previous, self._issued = self._issued, None
        if previous is not None:
            self._completed(previous)
        self._carrying = previous is not None and previous.approach and previous.carrying
        holds = self._hold_fn()
        if previous is not None and previous.approach and self._carrying:
            candidates = self._carried_choices(previous.job)
        else:
            candidates = self._choices()
        job, note = self._choose(candidates, holds)
        if previous is not None and previous.approach and job.same_as(previous.job):
            rest = previous.rest  # the waypoints first planned: same route as without a cut
            pick_at = -1 if self._carrying or job.pick not in rest else rest.index(job.pick)
            return self._issue(job, rest, pick_at, note, holds)
        waypoints, pick_at = self._waypoints(job)
        return self._issue(job, waypoints, pick_at, note, holds)

    # .................................................................. choosing

    def _choices(self) -> list[_Job]:
        """Empty-handed jobs, most preferred first (the order of the module docstring)."""
        jobs = [_Job(_COLLECT, s, s.out_state, self._product_out)
                for s in self.stations if s.out_slot]
        jobs += [_Job(_FILL, s, self._product_in, s.in_state) for s in self.stations if s.free]
        jobs.append(_Job(_DIRECT, None, self._product_in, self._product_out))
        return jobs

    def _carried_choices(self, job: _Job) -> list[_Job]:
        """With ``job``'s product in hand: its own place first, then other free stations
        (the product does not care which station inspects it)."""
        if job.kind != _FILL:
            return [job]
        others = [_Job(_FILL, s, job.pick, s.in_state)
                  for s in self.stations if s.free and s is not job.station]
        return [job, *others]

    def _choose(self, candidates: list[_Job], holds: HoldFn | None) -> tuple[_Job, str | None]:
        """The first job whose next slot is not held, with a note when it is not the first
        choice; the first choice when every one is held (the supervisor then waits)."""
        preferred = candidates[0]
        if holds is None:
            return preferred, None
        why = None
        for job in candidates:
            reason = holds(self._next_target(job))
            if reason is None:
                if job is preferred:
                    return job, None
                self._redirects += 1
                return job, f"{preferred.describe()} held: {why}"
            if job is preferred:
                why = reason
        return preferred, None

    def _hold_fn(self) -> HoldFn | None:
        """The operator's holds, or None when the run has no hold view (or redirecting
        is off). A hold for missing hand data holds every job alike: no reason to switch."""
        if not self.settings.redirect:
            return None
        view = self.context.optional_service(HoldView)
        if view is None:
            return None

        def operator_hold(target: str | None) -> str | None:
            hold = view.hold(target)
            if hold is None or hold.cause.is_perception:
                return None
            return hold.text

        return operator_hold

    # .................................................................. routes

    def _waypoints(self, job: _Job) -> tuple[tuple[str, ...], int]:
        """Waypoints from where the robot is, to the pick (unless it carries the product
        already), to the place; and the index of the pick among them (-1: picked)."""
        motions = self.context.workcell.motions
        start = job.place if self._carrying else job.pick
        waypoints: list[str] = []
        if self._location is None:
            waypoints.append(start)
        elif self._location != start:
            waypoints.extend(route(motions, self._location, start)[1:])
        if self._carrying:
            return tuple(waypoints), -1
        pick_at = len(waypoints) - 1
        waypoints.extend(route(motions, job.pick, job.place)[1:])
        return tuple(waypoints), pick_at

    def _next_target(self, job: _Job) -> str | None:
        """The first joint state the robot would head into for ``job`` from here."""
        for name in self._waypoints(job)[0]:
            if name != self._location:
                return name
        return None

    def _is_slot(self, name: str) -> bool:
        return self.context.workcell.critical_map.get(name) is not None

    def _issue(
        self,
        job: _Job,
        waypoints: tuple[str, ...],
        pick_at: int,
        note: str | None,
        holds: HoldFn | None,
    ) -> MotionRequest:
        """Hand ``waypoints`` to the supervisor; when the first slot on them is held, only
        up to the waypoint before it (a decision point), so the robot chooses again there."""
        purpose, name = job.describe(), f"{job.pick}->{job.place}"
        slot = next((i for i, w in enumerate(waypoints) if self._is_slot(w)), None)
        if (
            holds is not None
            and slot is not None
            and slot >= 1
            and holds(waypoints[slot]) is not None
        ):
            carrying = self._carrying or pick_at < slot
            head, rest = waypoints[:slot], waypoints[slot:]
            self._issued = _Issued(job, head, approach=True, carrying=carrying, rest=rest)
            return MotionRequest(
                name=f"{name} to {head[-1]}",
                waypoints=head,
                purpose=self._with_note(f"{purpose}, deciding at {head[-1]}", note),
            )
        self._issued = _Issued(job, waypoints, approach=False, carrying=False)
        return MotionRequest(name=name, waypoints=waypoints, purpose=self._with_note(purpose, note))

    @staticmethod
    def _with_note(purpose: str, note: str | None) -> str:
        return purpose if note is None else f"redirected: {purpose} ({note})"

    def _completed(self, issued: _Issued) -> None:
        """The robot completed ``issued``: it is at its last waypoint; a whole job's product
        is where the job put it."""
        if issued.waypoints:
            self._location = issued.waypoints[-1]
        if issued.approach:
            return
        job = issued.job
        self._location = job.place
        if job.kind == _FILL and job.station is not None:
            job.station.in_slot = True
        elif job.kind == _COLLECT and job.station is not None:
            job.station.out_slot = False
            self._tasks_completed += 1
        elif job.kind == _DIRECT:
            self._tasks_completed += 1
            self._direct += 1

    # ------------------------------------------------------------------ operator side

    def observe(self, event: EventRecord) -> None:
        """An ``area`` event: the hand entered an area, or left every area."""
        assert isinstance(event, AreaEvent)
        area = event.area
        entered = area is not None and area != self._hand_area
        self._hand_area = area
        if entered:
            self._operator_entered(str(area), float(event.t))

    def _operator_entered(self, area: str, t: float) -> None:
        for station in self.stations:
            if area == station.in_area and station.in_slot:
                station.in_slot = False
                station.inspecting_since = t
            elif (
                area == station.out_area
                and station.inspecting_since is not None
                and not station.out_slot
                and t - station.inspecting_since >= station.inspect_s
            ):
                station.inspecting_since = None
                station.out_slot = True
                self._inspected += 1

    # ------------------------------------------------------------------ belief

    def target_weights(self) -> dict[str, float]:
        """Which slots the operator has a reason to reach into now (TargetBelief).

        An in slot is expected while a product waits there or the robot is bringing one
        (an impatient operator reaches for it on its way). An out slot is expected while
        the operator inspects that station's product (it goes there next). Every other
        slot is not expected (0); areas that are no slot stay neutral. The prediction
        method caps what a 0 costs, because people also do what the task does not know
        of (move a product by hand, check a slot), and the task's own picture can be
        stale (a take or a place it did not see).
        """
        bringing = self._bringing()
        weights: dict[str, float] = {}
        for station in self.stations:
            expected = {
                station.in_area: station.in_slot or station is bringing,
                station.out_area: station.inspecting_since is not None,
            }
            for area, yes in expected.items():  # two slots may share an area
                weights[area] = max(weights.get(area, 0.0), 1.0 if yes else 0.0)
        return weights

    def _bringing(self) -> Station | None:
        """The station the robot is carrying a product to now, if any."""
        issued = self._issued
        if issued is None or issued.job.kind != _FILL:
            return None
        return issued.job.station

    def figures(self) -> dict[str, Any]:
        return {
            "tasks_completed": self._tasks_completed,
            "products_inspected": self._inspected,
            "direct_passes": self._direct,
            "redirects": self._redirects,
        }
