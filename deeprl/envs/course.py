"""The course's environments as :class:`~deeprl.envs.mdp.TabularMDP` definitions.

So far: the 4x3 gridworld of the decks (Russell & Norvig, ch. 17; the deck's value-iteration
example). More course MDPs (chain, A-E, recycling robot, bandits) follow the same pattern.
"""

from __future__ import annotations

import torch

from deeprl.envs.mdp import TabularMDP, tabular_mdp

# Directions in (dx, dy), with (1, 1) the bottom-left cell and y growing upwards.
MOVES = {"up": (0, 1), "down": (0, -1), "left": (-1, 0), "right": (1, 0)}
PERPENDICULAR = {"up": ("left", "right"), "down": ("left", "right"), "left": ("up", "down"), "right": ("up", "down")}


def gridworld_4x3(
    living_reward: float = -0.04,
    noise: float = 0.2,
    width: int = 4,
    height: int = 3,
    walls: tuple[tuple[int, int], ...] = ((2, 2),),
    terminals: dict[tuple[int, int], float] | None = None,
    start: tuple[int, int] = (1, 1),
) -> TabularMDP:
    """The 4x3 world: wall at (2,2), terminals (4,3)=+1 and (4,2)=-1, start (1,1).

    An action goes where intended with probability ``1 - noise`` and slips to each
    perpendicular side with ``noise / 2``; bumping into a wall or the edge stays put. Rewards
    follow the ``"state"`` convention: R(s) = ``living_reward`` in non-terminal cells, and a
    terminal's reward is its utility. States are named by (column, row) with (1,1) bottom-left.
    """
    if not 0.0 <= noise <= 1.0:
        raise ValueError(f"noise: expected a probability in [0, 1], got {noise}")
    terminals = {(4, 3): 1.0, (4, 2): -1.0} if terminals is None else terminals
    cells = [(x, y) for y in range(1, height + 1) for x in range(1, width + 1) if (x, y) not in walls]
    index = {cell: i for i, cell in enumerate(cells)}
    actions = tuple(MOVES)
    S, A = len(cells), len(actions)
    P = torch.zeros(S, A, S, dtype=torch.float64)

    def land(cell, direction):
        x, y = cell[0] + MOVES[direction][0], cell[1] + MOVES[direction][1]
        return (x, y) if (x, y) in index else cell  # wall or edge: stay put

    for cell, s in index.items():
        if cell in terminals:
            P[s, :, s] = 1.0  # absorbing; ignored by planners
            continue
        for a, action in enumerate(actions):
            P[s, a, index[land(cell, action)]] += 1.0 - noise
            for side in PERPENDICULAR[action]:
                P[s, a, index[land(cell, side)]] += noise / 2
    R = torch.tensor([terminals.get(cell, living_reward) for cell in cells], dtype=torch.float64)
    terminal = torch.tensor([cell in terminals for cell in cells])
    start_dist = torch.zeros(S, dtype=torch.float64)
    if start not in index:
        raise ValueError(f"start: {start} is a wall or outside the {width}x{height} grid")
    start_dist[index[start]] = 1.0
    mdp = tabular_mdp(cells, actions, P, R, terminal, start_dist, reward_convention="state", name="gridworld_4x3")
    return mdp


def grid_layout(mdp: TabularMDP, values: torch.Tensor, fmt: str = "{:6.2f}", wall: str = "  ####") -> str:
    """A per-state table printed as the grid, top row first (as the decks draw it)."""
    cells = mdp.states
    width = max(x for x, _ in cells)
    height = max(y for _, y in cells)
    rows = []
    for y in range(height, 0, -1):
        row = []
        for x in range(1, width + 1):
            row.append(fmt.format(values[cells.index((x, y))].item()) if (x, y) in cells else wall)
        rows.append(" ".join(row))
    return "\n".join(rows)
