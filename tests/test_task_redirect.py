"""QualityControlTask redirecting: choosing again at the waypoint before a held slot.

The workcell mirrors the default simulation: every route between two locations passes
through ``home``, so ``home`` is the decision point before each slot. Expected waypoints
are read off the ``motions`` below (a request runs from where the robot is, to the pick,
to the place; when its first slot is held as it is issued, it is cut at the waypoint
before that slot).
"""

from __future__ import annotations

from dataclasses import replace

from reachflow.builtins.kinematic import KinematicRobot
from reachflow.builtins.tasks import QualityControlTask
from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext
from reachflow.event_records import AreaEvent
from reachflow.events import EventBus
from reachflow.geometry import Area
from reachflow.holds import Hold, HoldCause
from reachflow.services import HoldView, ServiceDirectory
from reachflow.supervisor import RobotSupervisor
from reachflow.workcell.model import Workcell
from tests.test_tasks import make_workcell as tasks_workcell

JOINTS = {
    "home": (0.0, -1.5, 1.5, -1.5, -1.5, 0.0),
    "product_in": (1.2, -1.0, 1.9, -2.4, -1.5, 0.0),
    "product_out": (-1.2, -1.0, 1.9, -2.4, -1.5, 0.0),
    "qc1_in": (0.4, -1.2, 2.2, -2.6, -1.5, 0.0),
    "qc1_out": (0.45, -0.8, 1.5, -2.3, -1.5, 0.0),
    "qc2_in": (-0.4, -1.2, 2.2, -2.6, -1.5, 0.0),
    "qc2_out": (-0.45, -0.8, 1.5, -2.3, -1.5, 0.0),
}

MOTIONS = {
    "in_to_qc1": ("product_in", "home", "qc1_in"),
    "in_to_qc2": ("product_in", "home", "qc2_in"),
    "qc1_to_out": ("qc1_out", "home", "product_out"),
    "qc2_to_out": ("qc2_out", "home", "product_out"),
    "qc1_to_in": ("qc1_in", "home", "product_in"),
    "qc2_to_in": ("qc2_in", "home", "product_in"),
    "qc1_to_qc1_out": ("qc1_in", "qc1_out"),
    "in_to_out": ("product_in", "home", "product_out"),
    "out_to_in": ("product_out", "home", "product_in"),
    "out_to_qc1_out": ("product_out", "home", "qc1_out"),
}

OPTIONS = {
    "product_in": "product_in",
    "product_out": "product_out",
    "home": "home",
    "stations": [
        {"in": "qc1_in", "out": "qc1_out", "inspect_s": 1.0},
        {"in": "qc2_in", "out": "qc2_out", "inspect_s": 1.0},
    ],
    "redirect": True,
}


def make_workcell() -> Workcell:
    """The task tests' workcell (same slot areas and critical map), with routes through
    ``home`` and the operator's rest area N in front of the slots."""
    base = tasks_workcell()
    areas = {**base.areas, "N": Area("N", (0.3, 0.0, 0.8), 0.08, 0.1)}
    return replace(base, name="redirect-test", areas=areas, joint_states=JOINTS, motions=MOTIONS)


class FakeHolds:
    """A hold view of its own (the run's is the robot supervisor): ``held[joint_state]``
    is the operator's reason it gives; ``everything`` holds every joint state for lost
    hand data."""

    def __init__(self) -> None:
        self.held: dict[str, str] = {}
        self.everything: str | None = None

    def hold(self, target: str | None) -> Hold | None:
        if self.everything is not None:
            return Hold(HoldCause.PERCEPTION_LOST, self.everything)
        text = self.held.get(target) if target is not None else None
        return Hold(HoldCause.HAND_IN_AREA, text) if text is not None else None


def make(holds: FakeHolds | None, **options):
    clock = SimulatedClock()
    services = ServiceDirectory()
    if holds is not None:
        services.register(HoldView, holds, "the test")
    context = ComponentContext(make_workcell(), clock, lambda type, **f: {}, "task", services)
    task = QualityControlTask({**OPTIONS, **options}, context)
    task.open()
    return task


def enter(task, t, area):
    task.observe(AreaEvent(t=t, area=area))


def inspected(task, station, t):
    """The operator takes the product of ``station`` (1-based) and places it back."""
    enter(task, t, f"QC{station}_in")
    enter(task, t + 0.1, "N")
    enter(task, t + 2.0, f"QC{station}_out")
    enter(task, t + 2.1, "N")


def test_a_held_collect_is_replaced_by_a_fill_and_taken_later():
    holds = FakeHolds()
    task = make(holds)
    qc1, qc2 = task.stations
    qc1.out_slot = True  # an inspected product waits in QC1's out slot; QC1 is free again
    qc2.in_slot = True  # QC2 is busy
    holds.held["qc1_out"] = "hand in QC1_out"

    fill = task.next_motion(0.0)
    # From home: product_in, then in_to_qc1 (home, qc1_in); qc1_in is not held: not cut.
    assert fill.waypoints == ("product_in", "home", "qc1_in")
    assert fill.purpose == (
        "redirected: fill station 1: product_in -> qc1_in "
        "(collect station 1: qc1_out -> product_out held: hand in QC1_out)"
    )
    assert task.figures()["redirects"] == 1

    holds.held.clear()  # the hand left and its timer ran out
    collect = task.next_motion(4.0)  # qc1_to_qc1_out, then qc1_to_out
    assert collect.waypoints == ("qc1_out", "home", "product_out")
    assert collect.purpose == "collect station 1: qc1_out -> product_out"
    task.next_motion(6.0)
    assert task.figures()["tasks_completed"] == 1
    assert qc1.in_slot and not qc1.out_slot
    assert task.figures()["redirects"] == 1


def test_a_held_collect_with_every_station_busy_becomes_a_direct_pass():
    holds = FakeHolds()
    task = make(holds)
    qc1, qc2 = task.stations
    qc1.out_slot, qc1.in_slot, qc2.in_slot = True, True, True
    holds.held["qc1_out"] = "predicted reach to QC1_out"
    direct = task.next_motion(0.0)
    assert direct.waypoints == ("product_in", "home", "product_out")  # no slot: not cut
    assert direct.purpose.startswith("redirected: direct: product_in -> product_out (")
    assert direct.purpose.endswith("held: predicted reach to QC1_out)")


def test_a_fill_whose_in_slot_is_held_goes_to_the_other_free_station():
    holds = FakeHolds()
    task = make(holds)
    qc1, qc2 = task.stations
    holds.held["qc1_in"] = "hand in QC1_in"
    # Both free: fill station 1 (its next target, product_in, is not held); its slot is
    # held, so the request ends at home, the waypoint before it.
    approach = task.next_motion(0.0)
    assert approach.waypoints == ("product_in", "home")
    assert approach.purpose == "fill station 1: product_in -> qc1_in, deciding at home"
    assert task.figures()["redirects"] == 0

    place = task.next_motion(2.0)  # at home with the product, QC1_in still held
    assert place.waypoints == ("qc2_in",)
    assert place.purpose == (
        "redirected: fill station 2: product_in -> qc2_in "
        "(fill station 1: product_in -> qc1_in held: hand in QC1_in)"
    )
    task.next_motion(3.0)
    assert qc2.in_slot and not qc1.in_slot and qc1.free
    assert task.figures()["redirects"] == 1


def test_a_fill_waits_when_no_other_station_is_free():
    holds = FakeHolds()
    task = make(holds)
    qc2 = task.stations[1]
    qc2.in_slot = True
    holds.held["qc1_in"] = "hand in QC1_in"
    assert task.next_motion(0.0).waypoints == ("product_in", "home")  # fill 1, cut at home
    place = task.next_motion(2.0)
    assert place.waypoints == ("qc1_in",)  # nowhere else to go: the supervisor waits
    assert place.purpose == "fill station 1: product_in -> qc1_in"
    assert task.figures()["redirects"] == 0


def test_a_slot_free_again_at_the_decision_point_continues_the_planned_route():
    holds = FakeHolds()
    task = make(holds)
    assert task.next_motion(0.0).waypoints == ("product_in", "home", "qc1_in")  # fill 1
    holds.held["qc2_in"] = "hand left QC2_in"
    # From qc1_in, fill 2: qc1_to_in (home, product_in), in_to_qc2 (home, qc2_in).
    approach = task.next_motion(2.0)
    assert approach.waypoints == ("home", "product_in", "home")
    holds.held.clear()
    rest = task.next_motion(5.0)
    assert (rest.waypoints, rest.purpose) == (("qc2_in",), "fill station 2: product_in -> qc2_in")
    task.next_motion(6.0)
    assert task.stations[1].in_slot and task.figures()["redirects"] == 0


def test_redirect_off_never_asks_the_hold_view():
    holds = FakeHolds()
    task = make(holds, redirect=False)
    task.stations[0].out_slot = True
    holds.held["qc1_out"] = "hand in QC1_out"
    collect = task.next_motion(0.0)
    assert collect.purpose == "collect station 1: qc1_out -> product_out"  # the supervisor waits
    assert collect.waypoints == ("qc1_out", "home", "product_out")


def test_lost_hand_data_is_no_reason_to_switch():
    holds = FakeHolds()
    task = make(holds)
    task.stations[0].out_slot = True
    holds.everything = "perception lost: no hand data for 0.5 s"
    collect = task.next_motion(0.0)
    assert collect.purpose == "collect station 1: qc1_out -> product_out"
    assert task.figures()["redirects"] == 0


class Jobs:
    """Asks ``task`` for whole jobs: the requests up to one that is not cut short."""

    def __init__(self, task) -> None:
        self.task, self.t, self.requests = task, 0.0, []

    def next(self) -> tuple[str, tuple[str, ...]]:
        waypoints: tuple[str, ...] = ()
        while True:
            self.t += 1.0
            request = self.task.next_motion(self.t)
            self.requests.append(request)
            waypoints += request.waypoints
            purpose, cut, _ = request.purpose.partition(", deciding at ")
            if not cut:
                return purpose, waypoints


def run_script(task) -> tuple[list[tuple[str, tuple[str, ...]]], list]:
    """The same operator behaviour between the same jobs, whatever the task cuts."""
    jobs = Jobs(task)
    done = [jobs.next() for _ in range(3)]
    inspected(task, 1, jobs.t + 0.5)  # QC1's product is taken, inspected and placed
    jobs.t += 3.0
    done += [jobs.next() for _ in range(2)]
    return done, jobs.requests


def test_with_nothing_held_the_jobs_and_routes_are_those_without_redirecting():
    plain, plain_requests = run_script(make(None))
    cut, cut_requests = run_script(make(FakeHolds()))
    # Reasoned from the preference order: fill QC1, fill QC2, then (both busy) a direct
    # pass; the operator inspects QC1's product, so collect it, then refill QC1. Routes
    # from the motions: home -> product_in -> (in_to_qc1) home -> qc1_in, and so on.
    assert plain == [
        ("fill station 1: product_in -> qc1_in", ("product_in", "home", "qc1_in")),
        ("fill station 2: product_in -> qc2_in", ("home", "product_in", "home", "qc2_in")),
        ("direct: product_in -> product_out", ("home", "product_in", "home", "product_out")),
        ("collect station 1: qc1_out -> product_out", ("home", "qc1_out", "home", "product_out")),
        ("fill station 1: product_in -> qc1_in", ("home", "product_in", "home", "qc1_in")),
    ]
    # With a hold view holding nothing the task asks it, and changes nothing.
    assert cut == plain
    assert [(r.name, r.waypoints, r.purpose) for r in cut_requests] == [
        (r.name, r.waypoints, r.purpose) for r in plain_requests]
    assert len(cut_requests) == 5


def test_through_the_supervisor_a_hand_in_the_out_slot_redirects_the_robot():
    workcell = make_workcell()
    clock = SimulatedClock()
    bus = EventBus(clock)
    events: list[dict] = []
    bus.subscribe(lambda record: events.append(record.as_dict()))
    services = ServiceDirectory()
    robot = KinematicRobot({"speed": 1.0}, ComponentContext(workcell, clock, bus.emit,
                                                            "robot", services))
    robot.open()
    task = QualityControlTask(OPTIONS, ComponentContext(workcell, clock, bus.emit, "task",
                                                        services))
    task.open()
    dispatcher = RobotSupervisor(workcell, robot, task, clock, bus.emit)
    services.register(HoldView, dispatcher, "the robot supervisor")
    bus.subscribe(dispatcher.observe, RobotSupervisor.consumes)
    bus.subscribe(task.observe, QualityControlTask.consumes)
    clock.call_every(0.05, lambda: bus.emit("hand", position=[0.5, 0.0, 0.8], confidence=1.0))
    qc1, qc2 = task.stations
    qc1.out_slot, qc2.in_slot = True, True
    bus.emit("area", area="QC1_out", left=None, left_t=None)  # the hand is in QC1's out slot
    dispatcher.start()
    clock.advance_to(0.5)
    bus.emit("area", area=None, left="QC1_out", left_t=0.5)
    clock.advance_to(40.0)

    moving = [e for e in events if e["type"] == "robot" and e["state"] == "moving"]
    reasons = list(dict.fromkeys(e["reason"] for e in moving))
    assert reasons[0].startswith("redirected: fill station 1")
    assert reasons[0].endswith("held: hand in QC1_out)")
    assert reasons[1] == "collect station 1: qc1_out -> product_out"  # taken later
    assert not any(e["type"] == "robot" and e["state"] in ("waiting", "paused")
                   for e in events)
    figures = dispatcher.figures()
    assert figures["redirects"] == 1 and figures["stops"] == 0
    assert figures["tasks_completed"] >= 1
