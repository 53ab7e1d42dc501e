"""A live frame source on the wall clock: when its frames stop, the robot stops.

The sensor delivers frames of a visible marker, then nothing. The run's thread keeps
waking (idle ticks) while the reader thread waits for the device, so the dispatcher's
"perception lost" hold fires on time on the wall clock: the moving robot is paused and
no new motion starts while hand data is missing.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator

import numpy as np

from reachflow import hookimpl
from reachflow.components import Source
from reachflow.host import PluginHost, load_host
from reachflow.perception.frames import Frame
from reachflow.perception.projection import KINECT_V1
from reachflow.run import Run, RunOptions
from reachflow.workcell import load_workcell

SEEN_S = 1.0
SILENT_S = 1.5
HAND_LOST_S = 0.3


class SilentAfterASecond(Source):
    """30 frames a second of a red marker at 1.5 m in front of the sensor for
    ``SEEN_S``, then a device that delivers nothing for ``SILENT_S``, then the end."""

    type_name = "test-live-frames"
    produces = "frames"

    def frames(self) -> Iterator[Frame]:
        rgb = np.full((480, 640, 3), 90, dtype=np.uint8)
        rgb[235:245, 315:325] = (255, 0, 0)
        depth = np.full((480, 640), 1500, dtype=np.uint16)
        start = time.monotonic()
        seq = 0
        while time.monotonic() - start < SEEN_S:
            time.sleep(1 / 30)
            yield Frame(self.context.clock.now(), rgb, depth, KINECT_V1, seq)
            seq += 1
        time.sleep(SILENT_S)


class _Plugin:
    @hookimpl
    def reachflow_component_types(self):  # type: ignore[no-untyped-def]
        return [SilentAfterASecond]


WORKCELL = f"""\
reachflow: 1
sensor: {{type: test-live-frames}}
pose_model: {{type: colour-marker}}
localizer: {{method: pinhole}}
areas:
  N:  {{center: [1.5, 0.0, 0.0], radius: 0.08, height: 0.10}}
  Q1: {{center: [1.0, -0.6, 0.0], radius: 0.08, height: 0.10, critical: true}}
tracking: {{hand_lost_s: {HAND_LOST_S}}}
robot: {{type: kinematic, speed: 0.2}}
joint_states:
  home: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  q1:   [-0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
motions:
  to_q1: [home, q1]
  back: [q1, home]
critical_map: {{q1: Q1}}
task: {{type: cycle, resume_after_s: 0.2}}
outputs:
  - {{type: event-log, path: events.jsonl, hands: true}}
"""


def test_the_robot_is_paused_soon_after_the_frames_stop(tmp_path):
    host: PluginHost = load_host()
    host.register(_Plugin(), name="test-live")
    path = tmp_path / "live.yaml"
    path.write_text(WORKCELL)
    log = tmp_path / "events.jsonl"
    Run(load_workcell(path, host), host, RunOptions()).execute()
    events = [json.loads(line) for line in log.read_text().splitlines()]
    seen = [e["t"] for e in events if e["type"] == "hand" and e["position"] is not None]
    assert len(seen) > 10  # the marker was located while the frames came
    last_seen = seen[-1]
    robot = [e for e in events if e["type"] == "robot"]
    assert any(e["state"] == "moving" for e in robot if e["t"] < last_seen)
    lost = [e for e in robot if e["t"] > last_seen and e["state"] in ("stopping", "waiting")]
    assert lost and lost[0]["reason"].startswith("perception lost")
    # The hold comes at hand_lost_s, give or take an idle tick (50 ms); the bound is
    # loose so a busy machine does not fail it, and still far below the silence.
    deadline = last_seen + HAND_LOST_S + 0.5
    assert lost[0]["t"] <= deadline < last_seen + SILENT_S
    # And no motion starts while the hand is unseen.
    started = [e for e in robot if deadline < e["t"] and e["state"] == "moving"]
    assert started == []
