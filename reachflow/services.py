"""Typed services: what one component of a run offers to others, found by type.

Some components must see each other: a task that redirects asks which slots the operator
holds; a simulated operator reads which slots hold a product and moves its hand in the
robot's scene. Instead of a shared dict with string keys, a component type declares what
it ``provides`` and what it ``needs`` (or only ``wants``) as service classes below; the
run graph checks when the workcell is validated that every need has exactly one
provider, and a component asks for a service by its class::

    class MyOperator(Source):
        needs = (RobotScene, TaskView)

        def start(self) -> None:
            self.scene = self.context.service(RobotScene)

Services are available from ``start()`` on (every component is then built and open).
The core provides :class:`HoldView` (the run's hold policy, when the workcell has a
robot). A provider implements the service's methods itself; the classes here are
``typing.Protocol`` s, so nothing has to inherit from them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol, TypeVar, runtime_checkable

if TYPE_CHECKING:
    from reachflow.components import RobotStatus
    from reachflow.holds import Hold

T = TypeVar("T")


@runtime_checkable
class HoldView(Protocol):
    """Read-only view of the run's hold policy (provided by the core)."""

    def hold(self, joint_state: str | None) -> Hold | None:
        """Why the robot must not head into ``joint_state`` now, or None when it may.

        ``hold.cause`` (a :class:`reachflow.holds.HoldCause`) says whether the operator
        or missing hand data is the reason; ``hold.text`` is what the log says.
        """
        ...


@runtime_checkable
class StationView(Protocol):
    """One quality-control station as the task believes it to be (read only)."""

    @property
    def number(self) -> int: ...
    @property
    def in_state(self) -> str:
        """Joint state of the station's in slot."""
        ...
    @property
    def out_state(self) -> str: ...
    @property
    def in_area(self) -> str:
        """Key-area of the in slot (from ``critical_map``)."""
        ...
    @property
    def out_area(self) -> str: ...
    @property
    def inspect_s(self) -> float: ...
    @property
    def in_slot(self) -> bool:
        """A product waits in the in slot for the operator."""
        ...
    @property
    def inspecting_since(self) -> float | None:
        """When the operator took the product; None when not inspecting."""
        ...
    @property
    def out_slot(self) -> bool:
        """An inspected product waits in the out slot for the robot."""
        ...
    @property
    def free(self) -> bool:
        """Nothing in the in slot and nothing being inspected."""
        ...


@runtime_checkable
class TaskView(Protocol):
    """Read-only view of the bench as the task supervisor believes it to be: what a
    person at the bench would see (provided by the ``quality-control`` task)."""

    @property
    def stations(self) -> Sequence[StationView]: ...


@runtime_checkable
class TargetBelief(Protocol):
    """Where the task supervisor expects the operator's hand to go next (provided by the
    ``quality-control`` task): what the bench's state says, which the hand's motion
    cannot. A product waits in an in slot, or the robot brings one: the operator may
    reach for it; an empty slot with nothing coming and no product in hand to place is
    rarely the target. The prediction method weighs it against the hand's own evidence,
    capped (``prediction.options.belief_cap``), so a belief that is wrong delays a call
    instead of preventing it.
    """

    def target_weights(self) -> Mapping[str, float]:
        """Per key-area, how plausible a reach there is now, in [0, 1]: 1 expected,
        0 not expected. Areas not named are neutral (1)."""
        ...


@runtime_checkable
class RobotScene(Protocol):
    """A simulated robot's scene that an operator's hand can be put into (provided by the
    ``pybullet`` robot): the hand is a sphere whose distance to the arm is measured."""

    def add_hand(self, radius_m: float, rgb: Sequence[int] = ...) -> None:
        """Put the operator's hand into the scene as a sphere (``rgb``, 0-255: its colour,
        a glove's for a simulated camera that looks for one)."""
        ...

    def set_hand(self, position: Sequence[float] | None) -> None:
        """Move the hand (workcell frame, metres); None takes it out of reach."""
        ...

    def status(self) -> RobotStatus:
        """The robot's state and the joint state it is heading into."""
        ...

    @property
    def destination(self) -> str | None:
        """The last joint state of the current motion (where the robot will end up)."""
        ...

    @property
    def motion_number(self) -> int:
        """Counts the motions the robot was given: changes once per motion."""
        ...


@runtime_checkable
class ToolPosition(Protocol):
    """Where a robot says its tool is (provided by the ``pybullet`` and ``ur-rtde``
    robots): what ``reachflow teach base`` pairs with where the sensor sees the tool."""

    def tool_position(self) -> tuple[float, float, float]:
        """The tool centre point now, in the robot's own base frame, metres: for a UR
        the controller's actual TCP pose (``actual_TCP_pose``; its TCP offset as set
        on the pendant), for a simulated arm its forward kinematics."""
        ...

    def base_pose(self) -> tuple[Sequence[float], Sequence[float]]:
        """Where the robot's base stands in the workcell frame as configured: its
        ``base_position`` (metres) and ``base_rpy_deg`` (degrees), what ``reachflow
        teach base`` writes; with it a caller puts :meth:`tool_position` into the
        workcell frame."""
        ...




Capsule = tuple[tuple[float, float, float], tuple[float, float, float], float]
"""One piece of an arm's surface: ``(start, end, radius_m)``, workcell frame, metres."""


@runtime_checkable
class RobotGeometry(Protocol):
    """Where a simulated arm is now, read only (provided by the ``pybullet`` robot).

    For outputs that draw the arm (the ``rerun`` 3-D view): the joint values as the
    robot's own model has them at this instant, and its surface as capsules. Reading it
    moves nothing; call it on the run's thread, as everything else that touches the robot.
    """

    def joints(self) -> Sequence[float]:
        """The joint values now, radians, in the order of the workcell's joint states."""
        ...

    def arm_capsules(self) -> Sequence[Capsule]:
        """The arm's surface now, link by link, as capsules in the workcell frame."""
        ...

    def surface_model(self) -> ArmSurface:
        """The arm's model as placed in the workcell, to ask where its surface would be
        at other joint values (the swept volume of a motion not yet made)."""
        ...

    def joint_velocities(self) -> Sequence[float]:
        """The joint velocities now, radians per second."""
        ...

    def stop_joints(self) -> Sequence[float]:
        """Where the joints would come to rest if the robot were paused now (its present
        joints when it stands still): how far a pause still carries the arm."""
        ...


@runtime_checkable
class ArmSurface(Protocol):
    """An arm's surface as capsules at any joint values (:class:`reachflow.arm_model.URArm`)."""

    capsule_radius: Any
    """``(K,)`` radius of each capsule, metres."""

    def capsule_points(self, joints: Any) -> tuple[Any, Any]:
        """``(start, end)`` of every capsule, ``(N, K, 3)`` in the workcell frame, for
        joints ``(N, joints)``."""
        ...


SERVICES: tuple[type, ...] = (
    HoldView, TaskView, TargetBelief, RobotScene, ToolPosition, RobotGeometry
)
"""Every service a component may provide or need."""


def service_name(service: type) -> str:
    """How messages and ``reachflow graph`` name a service."""
    return service.__name__


class ServiceMissing(LookupError):
    """A component asked for a service no component of the run provides."""


class ServiceDirectory:
    """The providers of one run, by service class; filled by the run graph."""

    def __init__(self) -> None:
        self._providers: dict[type, object] = {}
        self._by: dict[type, str] = {}

    def register(self, service: type, provider: object, by: str) -> None:
        """``provider`` (named ``by`` in messages) offers ``service`` for this run."""
        if service in self._providers:
            raise ValueError(
                f"{by} and {self._by[service]} both provide {service_name(service)}; "
                "a run has one provider of each service"
            )
        self._providers[service] = provider
        self._by[service] = by

    def get(self, service: type[T], asked_by: str) -> T:
        provider = self._providers.get(service)
        if provider is None:
            raise ServiceMissing(
                f"{asked_by} needs {service_name(service)}, which no component of this run "
                "provides (declare it in `needs` so that validation reports it)"
            )
        return provider  # type: ignore[return-value]

    def find(self, service: type[T]) -> T | None:
        return self._providers.get(service)  # type: ignore[return-value]

    def providers(self) -> dict[str, str]:
        """Service name -> the component that provides it (for ``reachflow graph``)."""
        return {service_name(s): by for s, by in self._by.items()}


CORE_PROVIDES: tuple[type, ...] = (HoldView,)
"""Services the run itself provides: the robot supervisor's hold view."""
