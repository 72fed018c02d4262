"""The course MDPs' parameter checks, without torch: the builders in :mod:`deeprl.envs.course` call
them on their arguments, and validation calls them on a config's ``env.*`` keys before anything is
imported or built (a config error answers in well under a second). A check raises ``ValueError``
naming the parameter, the allowed values and the value."""

from __future__ import annotations

from typing import Any, Callable


def check_probability(name: str, value: float) -> None:
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name}: expected a probability in [0, 1], got {value}")


def check_at_least(name: str, value: int, low: int) -> None:
    if value < low:
        raise ValueError(f"{name}: expected an integer >= {low}, got {value}")


def grid_cells(width: int, height: int, walls) -> list[tuple[int, int]]:
    """The cells of a ``width`` x ``height`` grid off its ``walls``, row by row from (1, 1) bottom-left."""
    return [(x, y) for y in range(1, height + 1) for x in range(1, width + 1) if (x, y) not in walls]


def check_gridworld(noise: float, start: Any, width: int = 4, height: int = 3, walls=((2, 2),)) -> None:
    check_probability("noise", noise)
    cell = tuple(start) if hasattr(start, "__iter__") and not isinstance(start, str) else None  # a list, tuple or ListConfig
    if start != "any" and cell not in grid_cells(width, height, walls):
        raise ValueError(f"start: expected a cell (x, y) of the {width}x{height} grid off the walls, or 'any', got {start}")


def check_recycling(alpha: float, beta: float) -> None:
    for name, p in (("alpha", alpha), ("beta", beta)):
        check_probability(name, p)


def check_frozenlake(map_name: str) -> None:
    if map_name not in ("4x4", "8x8"):  # Gymnasium's maps; its own error is a bare KeyError
        raise ValueError(f"map_name: expected one of 4x4, 8x8, got {map_name!r}")


# env name -> (its check, the env keys it reads); the other course envs' keys are free numbers
COURSE_CHECKS: dict[str, tuple[Callable[..., None], tuple[str, ...]]] = {
    "gridworld": (check_gridworld, ("noise", "start")),
    "chain": (lambda length: check_at_least("length", length, 2), ("length",)),
    "five_state": (lambda slip_to_a: check_probability("slip_to_a", slip_to_a), ("slip_to_a",)),
    "recycling": (check_recycling, ("alpha", "beta")),
    "bandit10": (lambda k: check_at_least("k", k, 1), ("k",)),
    "frozenlake": (check_frozenlake, ("map_name",)),
}


def check_course_env(name: str, params: dict[str, Any]) -> None:
    """Check course env ``name``'s parameters (its ``env.*`` keys); ValueError on the first bad one."""
    check, keys = COURSE_CHECKS.get(name, (None, ()))
    if check is not None:
        check(**{k: params[k] for k in keys})
