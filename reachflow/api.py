"""The public plugin API: everything a plugin may import from reachflow, in one place.

A plugin imports from here (and the hook marker from the package root, ``from reachflow
import hookimpl``); every other module of reachflow is private and may change without
notice. ``tests/test_public_api.py`` checks that the first-party plugins under
``plugins/`` keep to this, and docs/plugins.md walks through writing each kind of
plugin with it.

Grouped by what a plugin author needs:

- **component bases and their contract**: :class:`Component` and its kinds,
  :class:`ComponentContext`, :class:`ComponentError`, :class:`RobotStatus`,
  :class:`MotionRequest`;
- **options declared once**: :class:`Settings`, :func:`option`;
- **services** components offer each other: :class:`HoldView`, :class:`TaskView`,
  :class:`StationView`, :class:`RobotScene`, :class:`ToolPosition`,
  :class:`RobotGeometry`, and the holds they answer with;
- **events** as typed records (what ``observe`` receives) and the dict form outputs get;
- **the clock**: :class:`Clock`, :class:`SimulatedClock`, :class:`WallClock`,
  :class:`Timer`;
- **data**: :class:`HandSample`, :class:`Frame`, :class:`Keypoint`, :class:`Area`,
  projection and sensor poses;
- **prediction**: the :class:`Predictor` base a prediction method (kind ``predictor``)
  implements, its :class:`Decision` and the :class:`SampleWindow` it reads;
- **cross-component checks**: the :class:`WorkcellProblem` a ``reachflow_check_workcell``
  implementation returns;
- **simulated-operator building blocks**: minimum-jerk reach and dwell paths, the
  simulated sensor's noise, its settings;
- **file helpers**: atomic writes, in-place edits of workcell numbers;
- **native libraries**: :func:`native_output_to_log` keeps what C code prints off the
  terminal.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.builtins.kinematic import KinematicRobot
from reachflow.clock import Clock, SimulatedClock, Timer, WallClock
from reachflow.components import (
    Component,
    ComponentContext,
    ComponentError,
    EmitFn,
    Event,
    MotionRequest,
    Output,
    PoseModel,
    Robot,
    RobotStatus,
    Source,
    Task,
)
from reachflow.event_records import (
    AreaEvent,
    ContactEvent,
    EventRecord,
    HandEvent,
    MotionEvent,
    OtherEvent,
    PredictionEvent,
    RobotEvent,
    SensorEvent,
    SummaryEvent,
    WarningEvent,
)
from reachflow.files import atomic_write
from reachflow.geometry import Area, area_containing
from reachflow.holds import Hold, HoldCause
from reachflow.native_output import native_output_to_log
from reachflow.perception.frames import Frame, Keypoint, depth_mm_from_metres
from reachflow.perception.projection import (
    KINECT_FOV_DEG,
    KINECT_SIZE,
    KINECT_V1,
    PinholeIntrinsics,
    SensorPose,
)
from reachflow.perception.recording import RecordingInfo, read_recording
from reachflow.prediction.base import UNDECIDED, Decision, Predictor, SampleWindow
from reachflow.samples import HandSample
from reachflow.services import (
    Capsule,
    HoldView,
    RobotGeometry,
    RobotScene,
    StationView,
    TaskView,
    ToolPosition,
)
from reachflow.settings import Settings, option
from reachflow.simulate.options import SimulatedSensorSettings
from reachflow.simulate.params import OperatorParams, Range, range_problems
from reachflow.simulate.paths import endpoint_in, plan_dwell, plan_reach
from reachflow.simulate.sensor import add_jitter, add_outliers, dropout_mask, sample_times
from reachflow.workcell.edit import YamlEditError, replace_numbers
from reachflow.workcell.errors import WorkcellProblem, did_you_mean
from reachflow.workcell.model import Workcell

__all__ = [
    "KINECT_FOV_DEG",
    "KINECT_SIZE",
    "KINECT_V1",
    "UNDECIDED",
    "Area",
    "AreaEvent",
    "Capsule",
    "Clock",
    "Component",
    "ComponentContext",
    "ComponentError",
    "ContactEvent",
    "Decision",
    "EmitFn",
    "Event",
    "EventRecord",
    "Frame",
    "HandEvent",
    "HandSample",
    "Hold",
    "HoldCause",
    "HoldView",
    "Keypoint",
    "KinematicRobot",
    "MotionEvent",
    "MotionRequest",
    "OperatorParams",
    "OtherEvent",
    "Output",
    "PinholeIntrinsics",
    "PoseModel",
    "PredictionEvent",
    "Predictor",
    "Range",
    "RecordingInfo",
    "Robot",
    "RobotEvent",
    "RobotGeometry",
    "RobotScene",
    "RobotStatus",
    "SampleWindow",
    "SensorEvent",
    "SensorPose",
    "Settings",
    "SimulatedClock",
    "SimulatedSensorSettings",
    "Source",
    "StationView",
    "SummaryEvent",
    "Task",
    "TaskView",
    "Timer",
    "ToolPosition",
    "WallClock",
    "WarningEvent",
    "Workcell",
    "WorkcellProblem",
    "YamlEditError",
    "add_jitter",
    "add_outliers",
    "area_containing",
    "atomic_write",
    "depth_mm_from_metres",
    "did_you_mean",
    "dropout_mask",
    "endpoint_in",
    "hookimpl",
    "native_output_to_log",
    "option",
    "plan_dwell",
    "plan_reach",
    "range_problems",
    "read_recording",
    "replace_numbers",
    "sample_times",
]
