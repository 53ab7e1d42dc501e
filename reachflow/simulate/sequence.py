"""Which areas the simulated operator visits, in order.

``task`` (the default) mimics the thesis' quality-control work: from a neutral area the
hand mostly goes to a critical one and back, with some neutral↔neutral and
critical↔critical moves. ``random`` picks any other area. An explicit list is followed
as given, repeated when more reaches are asked for.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence

import numpy as np

from reachflow.geometry import Area

MODES = ("task", "random")

NEUTRAL_TO_CRITICAL = 0.8
"""In ``task`` mode, the share of reaches from a neutral area that go to a critical one."""
CRITICAL_TO_NEUTRAL = 0.75
"""... and of reaches from a critical area that go back to a neutral one."""


def visit_order(
    areas: Mapping[str, Area],
    reaches: int,
    rng: np.random.Generator,
    sequence: str | Sequence[str] = "task",
) -> list[str]:
    """``reaches + 1`` area names, no name twice in a row; the first is where the hand starts.

    Raises :class:`ValueError` for an unknown mode or area name, or a list that would
    make the hand "reach" for the area it is already in.
    """
    if reaches < 0:
        raise ValueError(f"reaches: {reaches} must not be negative")
    if len(areas) < 2:
        raise ValueError("the simulated operator needs at least two areas to reach between")
    if isinstance(sequence, str):
        if sequence == "task":
            return _task_order(areas, reaches, rng)
        if sequence == "random":
            return _random_order(list(areas), reaches, rng)
        raise ValueError(f"sequence: unknown mode {sequence!r}; expected one of {MODES} or a list")
    return _explicit_order(areas, reaches, list(sequence))


def _random_order(names: list[str], reaches: int, rng: np.random.Generator) -> list[str]:
    order = [names[rng.integers(len(names))]]
    for _ in range(reaches):
        choices = [n for n in names if n != order[-1]]
        order.append(choices[rng.integers(len(choices))])
    return order


def _task_order(areas: Mapping[str, Area], reaches: int, rng: np.random.Generator) -> list[str]:
    neutral = [n for n, a in areas.items() if not a.critical]
    critical = [n for n, a in areas.items() if a.critical]
    if not neutral or not critical:
        return _random_order(list(areas), reaches, rng)
    order = [neutral[rng.integers(len(neutral))]]
    moves: Counter[tuple[str, str]] = Counter()
    for _ in range(reaches):
        here = order[-1]
        if areas[here].critical:
            same, other, p_other = critical, neutral, CRITICAL_TO_NEUTRAL
        else:
            same, other, p_other = neutral, critical, NEUTRAL_TO_CRITICAL
        same = [n for n in same if n != here]
        pool = other if not same or rng.uniform() < p_other else same
        # Prefer moves made less often, so every motion class gets a demonstration and
        # then judged repetitions instead of a few classes taking all the reaches.
        weights = np.array([1.0 / (1.0 + moves[(here, n)]) for n in pool])
        choice = pool[rng.choice(len(pool), p=weights / weights.sum())]
        moves[(here, choice)] += 1
        order.append(choice)
    return order


def _explicit_order(areas: Mapping[str, Area], reaches: int, names: list[str]) -> list[str]:
    for i, name in enumerate(names):
        if name not in areas:
            raise ValueError(
                f"sequence[{i}]: unknown area {name!r}; areas are {', '.join(areas)}"
            )
    # [N, R, N] is a closed loop: repeating it goes N R N R ..., not N R N N R N.
    loop = names[:-1] if len(names) > 1 and names[0] == names[-1] else names
    if len(loop) < 2:
        raise ValueError("sequence: name at least two different areas")
    order = [loop[i % len(loop)] for i in range(reaches + 1)]
    for i in range(1, len(order)):
        if order[i] == order[i - 1]:
            raise ValueError(
                f"sequence: {order[i]!r} follows itself; a reach must go to another area"
            )
    return order
