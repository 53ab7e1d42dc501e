"""The robot supervisor under the hold policy, on a simulated clock: when it pauses, and
exactly when it resumes.

The workcell below has resume_after_s = 1.0 and hand_lost_s = 0.5. Hand samples arrive
every 0.05 s unless a test says otherwise, so perception is never lost by accident.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import pytest

from reachflow.builtins.kinematic import KinematicRobot
from reachflow.clock import SimulatedClock
from reachflow.components import (
    ComponentContext,
    MotionRequest,
    Robot,
    RobotStatus,
    Task,
)
from reachflow.events import EventBus
from reachflow.geometry import Area
from reachflow.supervisor import RobotSupervisor
from reachflow.workcell.model import ComponentConfig, ReactionConfig, TrackingConfig, Workcell

RESUME = 1.0
HAND_PERIOD = 0.05


def make_workcell() -> Workcell:
    return Workcell(
        path=None,
        name="dispatcher-test",
        sensor=ComponentConfig("replay", {}, "sensor"),
        areas={
            "N": Area("N", (0.3, 0.0, 0.8), 0.08, 0.1),
            "QC1_in": Area("QC1_in", (0.7, -0.35, 0.8), 0.08, 0.1, critical=True),
            "QC2_in": Area("QC2_in", (0.7, 0.35, 0.8), 0.08, 0.1, critical=True),
        },
        tracking=TrackingConfig(hand_lost_s=0.5),
        robot=ComponentConfig("scripted", {}, "robot"),
        joint_states={
            "home": (0.0, -1.571, 1.571, -1.571, -1.571, 0.0),
            "qc1_in": (0.9, -1.2, 1.8, -2.1, -1.571, 0.0),
            "qc2_in": (-0.9, -1.2, 1.8, -2.1, -1.571, 0.0),
        },
        motions={
            "to_qc1": ("home", "qc1_in"),
            "to_qc2": ("home", "qc2_in"),
            "qc2_to_qc1": ("qc2_in", "qc1_in"),
        },
        critical_map={"qc1_in": "QC1_in", "qc2_in": "QC2_in", "home": None},
        resume_after_s=RESUME,
    )


class ScriptedRobot(Robot):
    """Stops and starts instantly and arrives only when the test says so."""

    type_name = "scripted"

    def __init__(self, options, context) -> None:
        super().__init__(options, context)
        self.calls: list[str] = []
        self._status = RobotStatus("idle")
        self._waypoints: list[str] = []
        self._motion: str | None = None
        self.at = "home"

    def _set(self, state: str, target: str | None = None, reason: str = "") -> None:
        self._status = RobotStatus(state, target, self._motion if target else None, reason)
        self.notify(self._status)

    def execute(self, motion: str, waypoints: Sequence[str]) -> None:
        self.calls.append(f"execute {motion}")
        self._motion, self._waypoints = motion, list(waypoints)
        while len(self._waypoints) > 1 and self._waypoints[0] == self.at:
            self._waypoints.pop(0)
        self._set("moving", self._waypoints.pop(0))

    def pause(self) -> None:
        self.calls.append("pause")
        if self._status.state == "moving":
            self._set("paused", self._status.target)

    def resume(self) -> None:
        self.calls.append("resume")
        if self._status.state == "paused":
            self._set("moving", self._status.target)

    def arrive(self) -> None:
        self.at = self._status.target or self.at
        if self._waypoints:
            self._set("moving", self._waypoints.pop(0))
        else:
            self._set("idle")

    def lose(self) -> None:
        self.at = None  # stopped somewhere between waypoints
        self._set("lost", self._status.target, "RTDE connection dropped")

    def back(self, state: str) -> None:
        self._set(state, self._status.target if state != "idle" else None)

    def status(self) -> RobotStatus:
        return self._status


class ListTask(Task):
    """Hands out the given motions in order, then nothing."""

    type_name = "list"

    def __init__(self, options, context, motions: Sequence[str] = ("to_qc1",)) -> None:
        super().__init__(options, context)
        self.pending = list(motions)
        self.asked_at: list[float] = []

    def next_motion(self, now: float) -> MotionRequest | None:
        self.asked_at.append(now)
        if not self.pending:
            return None
        name = self.pending.pop(0)
        return MotionRequest(name, self.context.workcell.motions[name], purpose=f"test {name}")


class Harness:
    """A workcell, a clock, an event bus and a dispatcher wired as the run graph does."""

    def __init__(self, *, act: bool = True, motions=("to_qc1",), robot_cls=ScriptedRobot,
                 robot_options=None, start=True, reactions=None) -> None:
        self.workcell = make_workcell()
        if reactions is not None:
            self.workcell = replace(self.workcell, reactions=ReactionConfig(**reactions))
        self.clock = SimulatedClock()
        self.bus = EventBus(self.clock)
        self.events: list[dict] = []
        self.bus.subscribe(lambda record: self.events.append(record.as_dict()))
        context = ComponentContext(self.workcell, self.clock, self.bus.emit, "robot")
        self.robot = robot_cls(robot_options or {}, context)
        self.robot.open()
        self.task = ListTask({}, context, motions)
        self.dispatcher = RobotSupervisor(
            self.workcell, self.robot, self.task, self.clock, self.bus.emit,
            act_on_predictions=act,
        )
        self.bus.subscribe(self.dispatcher.observe)
        self.hands = True
        self.hand_position: list[float] | None = [0.3, 0.0, 0.8]
        if start:
            self.dispatcher.start()

    def until(self, t: float) -> None:
        """Advance to ``t``, with a hand sample every HAND_PERIOD while hands are on."""
        while self.clock.now() < t - 1e-12:
            step = min(t, self.clock.now() + HAND_PERIOD) if self.hands else t
            self.clock.advance_to(step)
            if self.hands:
                self.bus.emit("hand", position=self.hand_position, confidence=1.0)

    def at(self, t: float, type: str, **fields) -> None:
        self.until(t)
        self.bus.emit(type, **fields)

    def predict(self, t: float, target: str | None) -> None:
        self.at(t, "prediction", origin="N", target=target, scores={})

    def state(self) -> str:
        return self.robot_events()[-1]["state"]

    def robot_events(self) -> list[dict]:
        return [e for e in self.events if e["type"] == "robot"]

    def first(self, state: str, after: float = -1.0) -> dict:
        return next(e for e in self.robot_events() if e["state"] == state and e["t"] > after)


def test_a_prediction_for_the_targets_area_pauses_the_robot():
    h = Harness()
    assert h.state() == "moving" and h.robot.status().target == "qc1_in"
    h.predict(0.2, "QC1_in")
    paused = h.robot_events()[-1]
    assert (paused["t"], paused["state"], paused["reason"]) == (
        0.2, "paused", "predicted reach to QC1_in")
    assert paused["target"] == "qc1_in" and paused["motion"] == "to_qc1"
    assert h.dispatcher.figures()["stops"] == 1


def test_with_pause_probability_the_robot_pauses_on_p_of_its_area_without_a_named_target():
    h = Harness(reactions={"pause_probability": 0.6, "geometry": False})
    h.at(0.2, "prediction", origin="N", target=None, scores={},
         probabilities={"QC1_in": 0.4, "QC2_in": 0.6})
    assert h.state() == "moving"  # QC2_in may be next, not the robot's area
    h.at(0.4, "prediction", origin="N", target=None, scores={},
         probabilities={"QC1_in": 0.7, "QC2_in": 0.3})
    paused = h.robot_events()[-1]
    assert (paused["t"], paused["state"], paused["reason"]) == (
        0.4, "paused", "predicted reach to QC1_in")
    h.at(0.6, "prediction", origin="N", target=None, scores={},
         probabilities={"QC1_in": 0.2, "QC2_in": 0.8})
    h.until(1.55)
    assert h.state() == "paused"  # fell below at 0.6: held for the resume time
    h.until(1.7)
    assert h.first("moving", after=0.6)["t"] == pytest.approx(1.6)


def test_without_pause_probability_probabilities_alone_never_pause():
    h = Harness()
    h.at(0.2, "prediction", origin="N", target=None, scores={},
         probabilities={"QC1_in": 0.9, "QC2_in": 0.1})
    h.until(1.0)
    assert "pause" not in h.robot.calls


def test_a_prediction_for_another_area_or_none_leaves_the_robot_alone():
    h = Harness()
    h.predict(0.2, "QC2_in")
    h.predict(0.4, None)
    h.predict(0.6, "N")
    h.until(3.0)
    assert "pause" not in h.robot.calls
    assert h.state() == "moving"


def test_the_resume_timer_restarts_on_every_prediction_for_the_area():
    h = Harness()
    h.predict(0.2, "QC1_in")
    h.predict(0.25, None)  # withdrawn: timer runs until 1.25 ...
    h.predict(0.6, "QC1_in")  # ... but restarts here
    h.predict(0.65, None)  # and the decision ends here: resume at 1.65
    h.until(1.6)
    assert h.state() == "paused"
    h.until(1.7)
    assert h.state() == "moving"
    resumed = h.first("moving", after=0.2)
    assert resumed["t"] == pytest.approx(0.65 + RESUME)
    assert h.robot.calls == ["execute to_qc1", "pause", "resume"]
    assert h.dispatcher.figures()["stops"] == 1  # one pause, held longer
    assert h.dispatcher.figures()["paused_s"] == pytest.approx(1.65 - 0.2, abs=1e-6)


def test_a_standing_prediction_holds_and_the_timer_starts_when_it_changes():
    h = Harness()
    h.predict(0.2, "QC1_in")
    h.until(5.0)  # the predictor never withdrew it: the reach is still heading there
    assert h.state() == "paused"
    h.predict(5.0, "QC2_in")  # another area does not resume early ...
    h.until(5.95)
    assert h.state() == "paused"
    h.until(6.05)  # ... it ends the QC1_in decision, and the timer runs from then
    assert h.first("moving", after=0.2)["t"] == pytest.approx(6.0)


def test_the_robot_stays_paused_while_the_hand_is_in_the_area():
    h = Harness()
    h.predict(0.2, "QC1_in")
    h.hand_position = [0.7, -0.35, 0.8]
    h.at(0.5, "area", area="QC1_in", left="N", left_t=0.1)
    h.predict(0.5, None)  # the tracker withdraws the decision on entry
    h.until(3.0)
    assert h.state() == "paused"
    assert h.robot_events()[-1]["reason"] == "hand in QC1_in"
    h.hand_position = [0.5, 0.0, 0.8]
    h.at(3.0, "area", area=None, left="QC1_in", left_t=2.95)
    h.until(3.95)
    assert h.state() == "paused" and h.robot_events()[-1]["reason"] == "hand left QC1_in"
    h.until(4.05)
    assert h.first("moving", after=0.2)["t"] == pytest.approx(4.0)


def test_the_hand_entering_the_area_unpredicted_pauses_at_once():
    h = Harness()
    h.at(0.7, "area", area="QC1_in", left="N", left_t=0.3)
    last = h.robot_events()[-1]
    assert (last["t"], last["state"], last["reason"]) == (0.7, "paused", "hand in QC1_in")


def test_hand_in_another_area_does_not_pause():
    h = Harness()
    h.at(0.7, "area", area="QC2_in", left="N", left_t=0.3)
    h.until(2.0)
    assert h.state() == "moving"


def test_perception_lost_pauses_and_resumes_after_valid_samples_return():
    h = Harness()
    h.until(1.0)
    h.hand_position = None  # the sensor still reports, but without a hand
    h.until(1.45)
    assert h.state() == "moving"
    h.until(1.55)
    lost = h.robot_events()[-1]
    # The last valid sample was at t = 1.0: lost at 1.5 exactly.
    assert (lost["t"], lost["state"]) == (1.5, "paused")
    assert lost["reason"] == "perception lost: no hand data for 0.5 s"
    h.hands = False  # the source goes silent altogether
    h.until(3.0)
    assert h.state() == "paused"
    h.hands, h.hand_position = True, [0.3, 0.0, 0.8]
    h.until(3.0 + HAND_PERIOD)  # first valid sample at 3.05
    h.until(4.0)
    assert h.state() == "paused"
    h.until(4.1)
    assert h.first("moving", after=1.5)["t"] == pytest.approx(3.05 + RESUME)
    # a pause for missing data is counted apart from the stops the operator's reaches caused
    figures = h.dispatcher.figures()
    assert (figures["perception_stops"], figures["stops"]) == (1, 0)


def test_a_source_silent_from_the_start_pauses_hand_lost_s_after_start():
    h = Harness(start=False)
    h.hands = False
    h.dispatcher.start()
    assert h.state() == "moving"
    h.until(1.0)
    lost = h.first("paused")
    assert (lost["t"], lost["reason"]) == (0.5, "perception lost: no hand data for 0.5 s")


def test_perception_lost_holds_a_motion_about_to_start_whatever_its_target():
    h = Harness()
    h.until(0.5)
    h.robot.arrive()  # to_qc1 done; the task has nothing more for now
    h.hand_position = None
    h.until(1.85)
    h.task.pending = ["to_qc2"]
    h.until(2.05)  # picked up by the next poll, at 1.9
    waiting = h.robot_events()[-1]
    assert waiting["t"] == pytest.approx(1.9)
    assert (waiting["state"], waiting["target"]) == ("waiting", "home")
    assert waiting["reason"] == "perception lost: no hand data for 0.5 s"
    h.hand_position = [0.3, 0.0, 0.8]
    h.until(3.0)  # valid again from 2.1
    assert h.robot.calls == ["execute to_qc1"]
    h.until(3.2)
    assert h.robot.calls == ["execute to_qc1", "execute to_qc2"]
    assert h.first("moving", after=0.5)["t"] == pytest.approx(2.1 + RESUME)


def test_a_new_motion_waits_while_its_first_target_is_held():
    h = Harness(motions=("to_qc2", "qc2_to_qc1"))
    h.hand_position = [0.7, -0.35, 0.8]
    h.at(0.3, "area", area="QC1_in", left=None, left_t=None)
    h.until(0.5)
    h.robot.arrive()  # to_qc2 done: resting at qc2_in, the next motion heads for qc1_in
    waiting = h.robot_events()[-1]
    assert (waiting["t"], waiting["state"], waiting["target"], waiting["reason"]) == (
        0.5, "waiting", "qc1_in", "hand in QC1_in")
    assert waiting["motion"] == "qc2_to_qc1"
    assert h.robot.calls == ["execute to_qc2"]
    h.hand_position = [0.3, 0.0, 0.8]
    h.at(1.0, "area", area="N", left="QC1_in", left_t=0.95)
    h.until(1.95)
    assert h.robot.calls == ["execute to_qc2"]
    h.until(2.05)
    assert h.robot.calls == ["execute to_qc2", "execute qc2_to_qc1"]
    assert h.first("moving", after=0.5)["t"] == pytest.approx(2.0)
    figures = h.dispatcher.figures()
    assert figures["waits"] == 1 and figures["stops"] == 0
    assert figures["waiting_s"] == pytest.approx(1.5)


def test_the_task_is_asked_after_each_motion_and_polled_when_it_has_none():
    h = Harness(motions=("to_qc1", "to_qc2"))
    h.until(0.5)
    h.robot.arrive()  # reaches qc1_in (it stood at home already): motion done
    assert h.robot.calls == ["execute to_qc1", "execute to_qc2"]
    assert h.task.asked_at == pytest.approx([0.0, 0.5])
    h.until(1.0)
    h.robot.arrive()
    h.robot.arrive()  # to_qc2 done at 1.0; the task has nothing more
    h.until(1.25)
    # Asked at 1.0, then every poll_s = 0.1 s.
    assert h.task.asked_at[2:] == pytest.approx([1.0, 1.1, 1.2])
    assert h.dispatcher.figures()["motions_completed"] == 2
    assert h.state() == "idle"


def test_without_predictions_the_operator_never_pauses_the_robot():
    h = Harness(act=False)
    h.predict(0.2, "QC1_in")
    h.at(0.4, "area", area="QC1_in", left="N", left_t=0.1)
    h.hands = False
    h.until(5.0)
    assert h.robot.calls == ["execute to_qc1"]
    assert h.state() == "moving"
    assert h.dispatcher.figures()["stops"] == 0


def test_a_lost_link_is_never_resumed_until_the_robot_reports_again():
    h = Harness()
    h.predict(0.2, "QC1_in")
    h.predict(0.3, None)  # hold until 1.3
    h.until(0.5)
    h.robot.lose()
    lost = h.robot_events()[-1]
    assert (lost["state"], lost["reason"]) == ("lost", "RTDE connection dropped")
    h.until(5.0)  # the hold expired long ago, yet nothing is commanded
    assert h.robot.calls == ["execute to_qc1", "pause"]
    assert h.state() == "lost"
    h.robot.back("paused")  # a fresh state: the dispatcher may act again
    assert h.robot.calls[-1] == "resume"
    assert h.state() == "moving"


def test_a_motion_interrupted_by_a_link_loss_is_issued_again_under_the_holds():
    h = Harness()
    h.until(0.5)
    h.robot.lose()
    h.hand_position = [0.7, -0.35, 0.8]
    h.at(1.0, "area", area="QC1_in", left="N", left_t=0.9)
    h.robot.back("idle")
    # Where the loss left the robot is unknown, so the motion is issued again from its
    # first waypoint (home, no area) ...
    assert h.robot.calls == ["execute to_qc1", "execute to_qc1"]
    assert h.robot.status().target == "home"
    assert h.task.asked_at == [0.0]  # the task never thought it was done
    h.until(1.5)
    h.robot.arrive()  # ... and it stops before heading into the occupied area
    last = h.robot_events()[-1]
    assert (last["state"], last["target"], last["reason"]) == (
        "paused", "qc1_in", "hand in QC1_in")


def test_shutdown_pauses_a_moving_robot():
    h = Harness()
    h.until(0.5)
    h.dispatcher.shutdown("data ended")
    last = h.robot_events()[-1]
    assert (last["state"], last["reason"]) == ("paused", "shutdown: data ended")
    assert h.dispatcher.figures()["stops"] == 0  # not the operator's doing
    h.predict(0.6, None)
    h.until(3.0)
    assert h.robot.calls == ["execute to_qc1", "pause"]


def test_with_the_kinematic_robot_a_pause_decelerates_before_standing_still():
    h = Harness(robot_cls=KinematicRobot, robot_options={"speed": 1.0, "start": "home"})
    h.until(0.2)
    assert h.state() == "moving"
    h.at(0.3, "area", area="QC1_in", left="N", left_t=0.2)
    states = [(e["state"], e["reason"]) for e in h.robot_events()]
    assert states[-1] == ("stopping", "hand in QC1_in")
    h.until(1.5)
    stopped = h.first("paused")
    # qc1_in is 0.9 rad away on joint 0 (120 deg/s): still accelerating at t = 0.3 s
    # (full speed at 0.4 s) at joint speed 0.3 * a; stop time = v / a = 0.3 s.
    assert 0.6 <= stopped["t"] <= 0.6 + 0.008 + 1e-9
    assert stopped["reason"] == "hand in QC1_in"
    h.at(1.5, "area", area=None, left="QC1_in", left_t=1.45)
    h.until(6.0)
    assert h.first("moving", after=0.3)["t"] == pytest.approx(2.5)
    assert h.first("idle", after=2.5)["reason"] == "finished to_qc1"
    assert h.robot.joints() == pytest.approx(h.workcell.joint_states["qc1_in"])
