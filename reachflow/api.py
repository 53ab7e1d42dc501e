"""The public plugin API: everything a plugin may import from reachflow, in one place.

A plugin imports from here (and the hook marker from the package root, ``from reachflow
import hookimpl``); every other module of reachflow is private and may change without
notice. ``tests/test_public_api.py`` checks that the first-party plugins under
``plugins/`` keep to this, and docs/plugins.md walks through writing each kind of
plugin with it.

Grouped by what a plugin author needs:

- **component bases and their contract**: :class:`Component` and its kinds,
  :class:`ComponentContext`, :class:`ComponentError`, :class:`RobotStatus`,
  :class:`MotionRequest`, :func:`checked_speed_scale` (a robot's ``set_speed_scale``);
- **options declared once**: :class:`Settings`, :func:`option`;
- **services** components offer each other: :class:`HoldView`, :class:`TaskView`,
  :class:`StationView`, :class:`TargetBelief`, :class:`RobotScene`, :class:`ToolPosition`,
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
  terminal;
- **commands that run a workcell's sensing alone** (``reachflow publish``): load it
  with :func:`check_workcell` (:class:`WorkcellInvalid` on errors), open its sensor and
  pose model with :func:`open_hand_stream` (:class:`SensingError`), and encode events as
  the event log does with :func:`encode_event`.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.arm_model import (
    FLANGE_LINK,
    LINK_NAMES,
    UR10,
    UR_ALPHA_RAD,
    UR_MODELS,
    LinkCapsule,
    URArm,
    URDimensions,
    link_capsules,
)
from reachflow.builtins.event_log import encode_event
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
    checked_speed_scale,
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
    SpeedEvent,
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
from reachflow.sensing import SensingError, open_hand_stream
from reachflow.services import (
    Capsule,
    HoldView,
    RobotGeometry,
    RobotScene,
    StationView,
    TargetBelief,
    TaskView,
    ToolPosition,
)
from reachflow.settings import Settings, option
from reachflow.simulate.options import SimulatedSensorSettings
from reachflow.simulate.params import OperatorParams, Range, range_problems
from reachflow.simulate.paths import endpoint_in, plan_dwell, plan_reach
from reachflow.simulate.sensor import add_jitter, add_outliers, dropout_mask, sample_times
from reachflow.workcell import WorkcellInvalid, check_workcell
from reachflow.workcell.edit import YamlEditError, replace_numbers
from reachflow.workcell.errors import WorkcellProblem, did_you_mean
from reachflow.workcell.model import Workcell

__all__ = [
    "FLANGE_LINK",
    "KINECT_FOV_DEG",
    "KINECT_SIZE",
    "KINECT_V1",
    "LINK_NAMES",
    "UNDECIDED",
    "UR10",
    "UR_ALPHA_RAD",
    "UR_MODELS",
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
    "LinkCapsule",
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
    "SensingError",
    "SensorEvent",
    "SensorPose",
    "Settings",
    "SimulatedClock",
    "SimulatedSensorSettings",
    "Source",
    "SpeedEvent",
    "StationView",
    "SummaryEvent",
    "TargetBelief",
    "Task",
    "TaskView",
    "Timer",
    "ToolPosition",
    "URArm",
    "URDimensions",
    "WallClock",
    "WarningEvent",
    "Workcell",
    "WorkcellInvalid",
    "WorkcellProblem",
    "YamlEditError",
    "add_jitter",
    "add_outliers",
    "area_containing",
    "atomic_write",
    "check_workcell",
    "checked_speed_scale",
    "depth_mm_from_metres",
    "did_you_mean",
    "dropout_mask",
    "encode_event",
    "endpoint_in",
    "hookimpl",
    "link_capsules",
    "native_output_to_log",
    "open_hand_stream",
    "option",
    "plan_dwell",
    "plan_reach",
    "range_problems",
    "read_recording",
    "replace_numbers",
    "sample_times",
]
