"""Key-areas are vertical cylinders: the thesis' inside test, exactly at its edges."""

from __future__ import annotations

import pytest

from reachflow.geometry import Area, area_containing

# Binary-exact numbers, so that "on the rim" is exactly on it in floating point.
CUP = Area("cup", (0.5, -0.25, 0.75), radius=0.125, height=0.0625)


@pytest.mark.parametrize(
    ("point", "inside"),
    [
        ((0.5, -0.25, 0.75), True),  # centre
        ((0.625, -0.25, 0.75), True),  # on the rim: distance == R counts as inside
        ((0.5, -0.125, 0.8125), True),  # rim and top face together
        ((0.5, -0.25, 0.6875), True),  # bottom face
        ((0.626, -0.25, 0.75), False),  # just outside the rim
        ((0.5, -0.25, 0.813), False),  # just above
        ((0.5, -0.25, 0.687), False),  # just below
        ((0.589, -0.161, 0.75), False),  # diagonal: sqrt(2)*0.089 = 0.1259 > R
        ((0.588, -0.162, 0.75), True),  # diagonal: sqrt(2)*0.088 = 0.1245 <= R
    ],
)
def test_inside_is_horizontal_distance_at_most_r_and_height_within_z(point, inside):
    assert CUP.contains(point) is inside


def test_a_point_high_above_the_area_is_not_in_it():
    """A hand passing over an area (lifted) must not count as a visit."""
    assert not CUP.contains((0.5, -0.25, 1.0))


def test_overlap_needs_both_horizontal_and_vertical_overlap():
    near = Area("near", (0.74, -0.25, 0.75), 0.125, 0.0625)  # 0.24 apart < 0.25
    apart = Area("apart", (0.76, -0.25, 0.75), 0.125, 0.0625)  # 0.26 apart
    stacked = Area("stacked", (0.5, -0.25, 0.9), 0.125, 0.0625)  # 0.15 above > 2 * 0.0625
    assert CUP.overlaps(near) and near.overlaps(CUP)
    assert not CUP.overlaps(apart)
    assert not CUP.overlaps(stacked)
    assert CUP.horizontal_distance(apart) == pytest.approx(0.26)


def test_area_containing_returns_the_first_match_in_workcell_order():
    other = Area("other", (0.55, -0.25, 0.75), 0.125, 0.0625)
    assert area_containing([CUP, other], (0.55, -0.25, 0.75)) is CUP
    assert area_containing([other, CUP], (0.55, -0.25, 0.75)) is other
    assert area_containing([CUP, other], (0.0, 0.0, 0.0)) is None
