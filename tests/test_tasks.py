"""CycleTask and QualityControlTask: what the robot is asked to do, and when."""

from __future__ import annotations

import pytest

from reachflow.builtins.kinematic import KinematicRobot
from reachflow.builtins.tasks import CycleTask, QualityControlTask
from reachflow.builtins.tasks.references import route
from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, ComponentError, MotionRequest
from reachflow.event_records import AreaEvent
from reachflow.events import EventBus
from reachflow.geometry import Area
from reachflow.services import TargetBelief
from reachflow.supervisor import RobotSupervisor
from reachflow.workcell.model import ComponentConfig, TrackingConfig, Workcell

JOINTS = {
    "home": (0.0, -1.5, 1.5, -1.5, -1.5, 0.0),
    "product_in": (0.3, -1.4, 1.6, -1.8, -1.5, 0.0),
    "product_out": (-0.3, -1.4, 1.6, -1.8, -1.5, 0.0),
    "above": (0.6, -1.6, 1.4, -1.4, -1.5, 0.0),
    "qc1_in": (0.9, -1.2, 1.8, -2.1, -1.5, 0.0),
    "qc1_out": (1.0, -1.2, 1.8, -2.1, -1.5, 0.0),
    "qc2_in": (-0.9, -1.2, 1.8, -2.1, -1.5, 0.0),
    "qc2_out": (-1.0, -1.2, 1.8, -2.1, -1.5, 0.0),
}


def make_workcell(**changes) -> Workcell:
    def area(name, y, critical=True):
        return Area(name, (0.7, y, 0.8), 0.05, 0.1, critical=critical)

    fields = dict(
        path=None,
        name="tasks-test",
        sensor=ComponentConfig("replay", {}, "sensor"),
        areas={
            "N": area("N", 0.0, critical=False),
            "QC1_in": area("QC1_in", -0.4),
            "QC1_out": area("QC1_out", -0.25),
            "QC2_in": area("QC2_in", 0.4),
            "QC2_out": area("QC2_out", 0.25),
        },
        tracking=TrackingConfig(hand_lost_s=0.5),
        joint_states=JOINTS,
        motions={
            "pick_place_a": ("home", "qc1_in", "home"),
            "in_to_qc1_over_the_fixture": ("product_in", "above", "qc1_in"),
            "pick_place_b": ("home", "qc2_in", "home"),
        },
        critical_map={
            "qc1_in": "QC1_in",
            "qc1_out": "QC1_out",
            "qc2_in": "QC2_in",
            "qc2_out": "QC2_out",
        },
        resume_after_s=1.0,
    )
    fields.update(changes)
    return Workcell(**fields)


def make(cls, options, workcell=None, clock=None):
    workcell = workcell or make_workcell()
    clock = clock or SimulatedClock()
    context = ComponentContext(workcell, clock, lambda type, **f: {"type": type, **f}, "task")
    task = cls(options, context)
    task.open()
    return task


# --------------------------------------------------------------------------- cycle


def test_cycle_plays_every_motion_in_file_order_and_repeats():
    task = make(CycleTask, {})
    names = [task.next_motion(float(i)).name for i in range(7)]
    assert names == ["pick_place_a", "in_to_qc1_over_the_fixture", "pick_place_b"] * 2 + [
        "pick_place_a"
    ]
    first = make(CycleTask, {}).next_motion(0.0)
    assert first == MotionRequest("pick_place_a", ("home", "qc1_in", "home"), "cycle: pick_place_a")
    # 7 requests: the first 6 have completed, which is two full passes through the list.
    assert task.figures() == {"motions_completed": 6, "cycles": 2}


def test_cycle_with_chosen_motions_played_once():
    task = make(CycleTask, {"motions": ["pick_place_b", "pick_place_a"], "repeat": False})
    assert task.next_motion(0.0).name == "pick_place_b"
    assert task.next_motion(1.0).name == "pick_place_a"
    assert task.next_motion(2.0) is None
    assert task.next_motion(3.0) is None
    assert task.figures() == {"motions_completed": 2, "cycles": 1}


def test_cycle_dwells_between_motions():
    task = make(CycleTask, {"dwell_s": 0.5})
    assert task.poll_s == 0.5  # the dispatcher comes back exactly when the rest is over
    assert task.next_motion(0.0) is not None
    assert task.next_motion(2.0) is None  # first motion just completed: rest from 2.0
    assert task.next_motion(2.4) is None
    assert task.next_motion(2.5).name == "in_to_qc1_over_the_fixture"
    assert task.figures()["motions_completed"] == 1


def test_cycle_rejects_unknown_motions_with_advice():
    with pytest.raises(ComponentError, match=r"motions\[1\]: unknown motion 'pick_plac_a'; "
                                              r"did you mean 'pick_place_a'\?"):
        make(CycleTask, {"motions": ["pick_place_a", "pick_plac_a"]})
    with pytest.raises(ComponentError, match="add `motions:`"):
        make(CycleTask, {}, make_workcell(motions={}))


def test_cycle_through_the_dispatcher_on_the_kinematic_robot():
    workcell = make_workcell()
    clock = SimulatedClock()
    bus = EventBus(clock)
    events = []
    bus.subscribe(lambda record: events.append(record.as_dict()))
    context = ComponentContext(workcell, clock, bus.emit, "robot")
    robot = KinematicRobot({"speed": 1.0}, context)
    robot.open()
    task = CycleTask({"dwell_s": 0.25, "repeat": False}, context)
    task.open()
    dispatcher = RobotSupervisor(workcell, robot, task, clock, bus.emit, act_on_predictions=False)
    bus.subscribe(dispatcher.observe)
    dispatcher.start()
    clock.advance_to(60.0)
    robot_events = [e for e in events if e["type"] == "robot"]
    starts = []  # (t, motion) of the first moving event of each motion
    for e in robot_events:
        if e["state"] == "moving" and (not starts or starts[-1][1] != e["motion"]):
            starts.append((e["t"], e["motion"]))
    assert [name for _, name in starts] == [
        "pick_place_a", "in_to_qc1_over_the_fixture", "pick_place_b"]
    finished = [e for e in robot_events if e["state"] == "idle" and e["t"] > 0]
    assert [e["reason"] for e in finished] == [f"finished {name}" for _, name in starts]
    # Each next motion starts dwell_s after the previous one finished.
    for done, (t_next, _) in zip(finished, starts[1:], strict=False):
        assert t_next == pytest.approx(done["t"] + 0.25, abs=1e-9)
    assert dispatcher.figures()["motions_completed"] == 3
    assert robot.joints() == pytest.approx(JOINTS["home"])


# --------------------------------------------------------------------------- quality control

QC_OPTIONS = {
    "product_in": "product_in",
    "product_out": "product_out",
    "home": "home",
    "stations": [
        {"in": "qc1_in", "out": "qc1_out", "inspect_s": 1.0},
        {"in": "qc2_in", "out": "qc2_out"},
    ],
}


def enter(task, t, area):
    task.observe(AreaEvent(t=t, area=area))


def test_routes_prefer_a_workcell_motion_between_the_two_locations():
    motions = make_workcell().motions
    assert route(motions, "product_in", "qc1_in") == ("product_in", "above", "qc1_in")
    assert route(motions, "qc1_in", "product_in") == ("qc1_in", "product_in")


def test_quality_control_fills_stations_then_passes_directly_then_collects():
    task = make(QualityControlTask, QC_OPTIONS)
    fill1 = task.next_motion(0.0)
    assert fill1.waypoints == ("product_in", "above", "qc1_in")  # from home, over the fixture
    assert fill1.purpose == "fill station 1: product_in -> qc1_in"
    fill2 = task.next_motion(1.0)  # fill1 done: a product waits in QC1's in slot
    assert fill2.waypoints == ("product_in", "qc2_in")
    direct = task.next_motion(2.0)  # both stations busy
    assert direct.waypoints == ("product_in", "product_out")
    assert direct.purpose == "direct: product_in -> product_out"

    enter(task, 2.5, "QC1_in")  # the operator takes the product: QC1 is inspecting
    enter(task, 2.6, None)
    assert task.next_motion(3.0).purpose.startswith("direct")  # still busy: inspecting

    enter(task, 3.2, "QC1_out")  # 0.7 s after taking it: shorter than inspect_s, not placed
    enter(task, 3.3, None)
    enter(task, 3.8, "QC1_out")  # 1.3 s after: placed in the out slot
    collect = task.next_motion(4.0)
    assert collect.waypoints == ("qc1_out", "product_out")
    assert collect.purpose == "collect station 1: qc1_out -> product_out"

    refill = task.next_motion(5.0)  # collected; QC1 is free again
    assert refill.waypoints == ("product_in", "above", "qc1_in")
    assert task.figures() == {
        "tasks_completed": 3, "products_inspected": 1, "direct_passes": 2, "redirects": 0}


def test_operator_signals_need_a_product_in_the_slot():
    task = make(QualityControlTask, QC_OPTIONS)
    enter(task, 0.1, "QC1_in")  # nothing there yet
    enter(task, 0.2, "QC1_out")
    assert task.stations[0].inspecting_since is None and not task.stations[0].out_slot
    task.next_motion(0.0)
    task.next_motion(1.0)  # QC1's in slot is occupied now
    enter(task, 1.5, "QC1_in")
    assert task.stations[0].inspecting_since == 1.5
    # Staying in the area (another event naming it) is not a second entry.
    enter(task, 1.7, "QC1_in")
    assert task.stations[0].inspecting_since == 1.5


def test_the_task_reads_operator_signals_from_area_events_only():
    # The tracker emits one `area` event per entry; the `motion` event that completes the
    # reach follows it and is not delivered to the task (it does not consume it).
    task = make(QualityControlTask, QC_OPTIONS)
    bus = EventBus(SimulatedClock())
    bus.subscribe(task.observe, QualityControlTask.consumes)
    task.next_motion(0.0)
    task.next_motion(1.0)  # QC1's in slot is occupied now
    bus.emit("motion", origin="N", target="QC1_in", learnt=False)
    assert task.stations[0].inspecting_since is None
    bus.emit("area", area="QC1_in", left=None, left_t=None)
    assert task.stations[0].inspecting_since == 0.0


def test_the_task_expects_reaches_to_stocked_in_slots_and_to_the_out_slot_of_its_product():
    task = make(QualityControlTask, QC_OPTIONS)
    assert isinstance(task, TargetBelief)
    # nothing anywhere yet, the robot not yet asked: no slot is a reason to reach
    assert task.target_weights() == {"QC1_in": 0.0, "QC1_out": 0.0, "QC2_in": 0.0, "QC2_out": 0.0}
    task.next_motion(0.0)  # the robot brings a product to QC1: an operator may reach for it
    assert task.target_weights()["QC1_in"] == 1.0
    assert task.target_weights()["QC2_in"] == 0.0
    task.next_motion(1.0)  # QC1 stocked, the robot brings one to QC2
    weights = task.target_weights()
    assert weights["QC1_in"] == weights["QC2_in"] == 1.0
    assert weights["QC1_out"] == weights["QC2_out"] == 0.0
    enter(task, 1.5, "QC1_in")  # taken: the operator inspects QC1's product
    enter(task, 1.6, None)
    weights = task.target_weights()
    assert weights["QC1_out"] == 1.0  # where it goes next
    assert weights["QC1_in"] == 0.0 and weights["QC2_out"] == 0.0
    assert weights["QC2_in"] == 1.0  # still stocked
    enter(task, 3.0, "QC1_out")  # placed: nothing of QC1's left in the operator's hands
    enter(task, 3.1, None)
    weights = task.target_weights()
    assert weights["QC2_in"] == 1.0 and weights["QC1_out"] == 0.0
    assert "N" not in weights  # not a slot: neutral


def test_without_home_the_first_motion_starts_at_its_pick_location():
    options = {key: value for key, value in QC_OPTIONS.items() if key != "home"}
    task = make(QualityControlTask, options)
    assert task.next_motion(0.0).waypoints == ("product_in", "above", "qc1_in")


def test_quality_control_checks_its_references_at_open():
    with pytest.raises(ComponentError, match=r"product_out: unknown joint state 'product_ot'; "
                                              r"did you mean 'product_out'\?.*valid: home, "):
        make(QualityControlTask, {**QC_OPTIONS, "product_out": "product_ot"})
    bad_station = {**QC_OPTIONS, "stations": [{"in": "qc1_in", "out": "qc3_out"}]}
    with pytest.raises(ComponentError, match=r"stations\[0\]\.out: unknown joint state 'qc3_out'"):
        make(QualityControlTask, bad_station)
    unmapped = {**QC_OPTIONS, "stations": [{"in": "above", "out": "qc1_out"}]}
    with pytest.raises(ComponentError, match=r"stations\[0\]\.in: joint state 'above' has no "
                                              r"area in critical_map"):
        make(QualityControlTask, unmapped)


def test_the_pendant_task_never_issues_a_motion():
    from reachflow.builtins.tasks import PendantTask

    task = PendantTask({}, None)  # type: ignore[arg-type]
    assert all(task.next_motion(t) is None for t in (0.0, 1.0, 1e6))
