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
naming a new area, or a ``motion`` event whose target the ``area`` events had not already
reported (the tracker sends both for one entry; it counts once).

``open()`` registers the task as ``context.shared["reachflow.task"]``, so a simulated
operator in the same run (sensor ``pybullet-operator``) can read which slots hold a
product, as a person at the bench would see it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from reachflow.builtins.tasks.references import route, unknown_name
from reachflow.components import ComponentContext, ComponentError, Event, MotionRequest, Task

_FILL, _COLLECT, _DIRECT = "fill", "collect", "direct"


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


@dataclass(frozen=True)
class _Job:
    kind: str
    station: Station | None
    place: str


class QualityControlTask(Task):
    """Feeds QC stations from ``product_in`` and clears their out slots to ``product_out``."""

    type_name = "quality-control"
    description = (
        "The thesis' quality-control supervisor: products in → QC stations → products out, "
        "direct passes when the stations are busy, operator signals from reaches."
    )
    options_schema = {
        "type": "object",
        "additionalProperties": False,
        "required": ["product_in", "product_out", "stations"],
        "properties": {
            "product_in": {
                "type": "string",
                "description": "Joint state where the robot picks new products.",
            },
            "product_out": {
                "type": "string",
                "description": "Joint state where the robot delivers finished products.",
            },
            "stations": {
                "type": "array",
                "minItems": 1,
                "description": "QC stations (two in the thesis); each slot's area comes from "
                "critical_map.",
                "items": {
                    "type": "object",
                    "additionalProperties": False,
                    "required": ["in", "out"],
                    "properties": {
                        "in": {
                            "type": "string",
                            "description": "Joint state of the station's in slot.",
                        },
                        "out": {
                            "type": "string",
                            "description": "Joint state of the station's out slot.",
                        },
                        "inspect_s": {
                            "type": "number",
                            "minimum": 0,
                            "default": 0,
                            "description": "Shortest inspection: reaching the out slot "
                            "sooner after taking the product does not count as placing it.",
                        },
                    },
                },
            },
            "home": {
                "type": "string",
                "description": "Joint state the robot starts at (default: unknown; the first "
                "motion then starts at its pick location).",
            },
        },
    }

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.stations: list[Station] = []
        self._product_in = ""
        self._product_out = ""
        self._location: str | None = None
        self._job: _Job | None = None
        self._hand_area: str | None = None
        self._tasks_completed = 0
        self._inspected = 0
        self._direct = 0

    # ------------------------------------------------------------------ set-up

    def open(self) -> None:
        self.context.shared["reachflow.task"] = self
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

        self._product_in = joint_state("product_in", self.options.get("product_in"))
        self._product_out = joint_state("product_out", self.options.get("product_out"))
        home = self.options.get("home")
        self._location = joint_state("home", home) if home is not None else None
        stations = self.options.get("stations") or []
        if not stations:
            raise ComponentError("stations: give at least one {in: JOINT_STATE, out: ...}")
        for i, spec in enumerate(stations):
            key = f"stations[{i}]"
            in_state = joint_state(f"{key}.in", spec.get("in"))
            out_state = joint_state(f"{key}.out", spec.get("out"))
            self.stations.append(
                Station(
                    number=i + 1,
                    in_state=in_state,
                    out_state=out_state,
                    in_area=slot_area(f"{key}.in", in_state),
                    out_area=slot_area(f"{key}.out", out_state),
                    inspect_s=float(spec.get("inspect_s", 0.0)),
                )
            )

    # ------------------------------------------------------------------ robot side

    def next_motion(self, now: float) -> MotionRequest | None:
        if self._job is not None:
            self._finish(self._job)
            self._job = None
        for station in self.stations:
            if station.out_slot:
                return self._request(_Job(_COLLECT, station, self._product_out),
                                     station.out_state)
        for station in self.stations:
            if station.free:
                return self._request(_Job(_FILL, station, station.in_state), self._product_in)
        return self._request(_Job(_DIRECT, None, self._product_out), self._product_in)

    def _request(self, job: _Job, pick: str) -> MotionRequest:
        """Waypoints from where the robot is, to ``pick``, to ``job.place``."""
        motions = self.context.workcell.motions
        waypoints: list[str] = []
        if self._location is None:
            waypoints.append(pick)
        elif self._location != pick:
            waypoints.extend(route(motions, self._location, pick)[1:])
        waypoints.extend(route(motions, pick, job.place)[1:])
        self._job = job
        where = f" station {job.station.number}" if job.station is not None else ""
        return MotionRequest(
            name=f"{pick}->{job.place}",
            waypoints=tuple(waypoints),
            purpose=f"{job.kind}{where}: {pick} -> {job.place}",
        )

    def _finish(self, job: _Job) -> None:
        """The robot completed ``job``: the product is where the job put it."""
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

    def observe(self, event: Event) -> None:
        kind = event.get("type")
        if kind == "area":
            area = event.get("area")
        elif kind == "motion":
            area = event.get("target")
        else:
            return
        entered = area is not None and area != self._hand_area
        self._hand_area = area
        if entered:
            self._operator_entered(str(area), float(event.get("t", self.context.clock.now())))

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

    def figures(self) -> dict[str, Any]:
        return {
            "tasks_completed": self._tasks_completed,
            "products_inspected": self._inspected,
            "direct_passes": self._direct,
        }
