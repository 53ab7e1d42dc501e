"""The viewer's default layout: the bench in 3-D, and beside it what the predictor
believed and what the robot did, on one time axis.

Without it Rerun tiles one small view per entity (a dozen plots for a five-area bench),
and the 3-D view, the one that answers "where", gets a twelfth of the window. A user
can still rearrange everything; "reset to default" comes back here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from reachflow.api import Area

EYE_OFFSET_M = (-1.1, -0.9, 0.9)
"""Where the camera sits relative to the areas' centre: behind and above the operator
(who works from -x, facing the robot at +x), so that hand, areas and arm are all in view."""


def default_blueprint(rrb: Any, areas: Mapping[str, Area]) -> Any:
    """3-D view on the left; scores, robot log and events stacked on the right."""
    centre = (
        np.mean([area.center for area in areas.values()], axis=0)
        if areas else np.zeros(3)
    )
    eye = rrb.EyeControls3D(
        position=[float(c + o) for c, o in zip(centre, EYE_OFFSET_M, strict=True)],
        look_target=[float(c) for c in centre],
        eye_up=[0.0, 0.0, 1.0],
    )
    scene = rrb.Spatial3DView(
        name="bench", origin="/", contents=["/areas/**", "/hand/**", "/prediction/**",
                                            "/robot/arm", "/robot/hold", "/contacts"],
        eye_controls=eye,
    )
    right = rrb.Vertical(
        rrb.TimeSeriesView(name="scores per area", origin="/scores"),
        rrb.TextLogView(name="robot", origin="/robot/state"),
        rrb.Tabs(
            rrb.TextLogView(name="events", origin="/log"),
            rrb.TimeSeriesView(name="joints (rad)", origin="/robot/joints"),
            rrb.TimeSeriesView(name="hand lost", origin="/hand/lost"),
        ),
        row_shares=[2, 2, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(scene, right, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed"),
    )
