"""A small Pac-Man as a course MDP, for approximate Q-learning with the decks' features (*Module 4:
Reinforcement Learning*, 4.5 "Example: Pac-Man Features"; *INFOB2KI*, "Feature-Based Representations").

The maze (``MAZE``: ``#`` wall, ``.`` food, ``P`` Pac-Man's start, ``G`` the ghost's) is 5 x 3 inside
its walls, 12 open cells, 3 food. A state is (Pac-Man's cell, the ghost's cell, the food left), plus
two terminal states, ``win`` and ``lose``: 794 states in all, few enough for value iteration to give
the optimum that the features' linear Q-function is scored against. One step, with the rewards of
the Berkeley Pac-Man projects the decks' example comes from:

1. Pac-Man moves north, south, east or west (into a wall: stays), or stops: -1 (``step_reward``).
2. Onto the ghost: ``lose``, ``lose_reward``.
3. Onto food: it is eaten, ``food_reward``; the last one: ``win``, ``win_reward`` as well.
4. The ghost moves to one of its neighbouring open cells, uniformly at random (it never stops).
5. Onto Pac-Man: ``lose``.

States are named ``(pacman, ghost, food)``, the cells (column, row) with (1, 1) bottom-left and food
a tuple of the cells still holding some. Transition rewards R(s, a, s').
"""

from __future__ import annotations

import functools
import itertools
from collections import deque

import torch

from deeprl.envs.mdp import TabularMDP, tabular_mdp

MAZE = (
    "#######",
    "#. G .#",
    "#.### #",
    "#P    #",
    "#######",
)
ACTIONS = ("north", "south", "east", "west", "stop")
STEP = {"north": (0, 1), "south": (0, -1), "east": (1, 0), "west": (-1, 0), "stop": (0, 0)}


def layout(maze: tuple[str, ...] = MAZE) -> dict:
    """The maze's open cells, food, starts and its maze distances (breadth-first, between every two cells)."""
    height = len(maze) - 2
    cells, food, start = [], [], {}
    for r, row in enumerate(maze[1:-1]):
        for c, ch in enumerate(row[1:-1]):
            cell = (c + 1, height - r)
            if ch != "#":
                cells.append(cell)
            if ch == ".":
                food.append(cell)
            if ch in "PG":
                start[ch] = cell
    cells.sort(key=lambda xy: (xy[1], xy[0]))
    open_cells = set(cells)
    distance = {}
    for source in cells:
        seen, queue = {source: 0}, deque([source])
        while queue:
            x, y = queue.popleft()
            for dx, dy in STEP.values():
                nxt = (x + dx, y + dy)
                if nxt in open_cells and nxt not in seen:
                    seen[nxt] = seen[(x, y)] + 1
                    queue.append(nxt)
        distance.update({(source, target): d for target, d in seen.items()})
    return {"cells": cells, "food": tuple(sorted(food, key=lambda xy: (xy[1], xy[0]))), "pacman": start["P"],
            "ghost": start["G"], "distance": distance, "open": open_cells}


def move(cell, action: str, open_cells) -> tuple[int, int]:
    nxt = (cell[0] + STEP[action][0], cell[1] + STEP[action][1])
    return nxt if nxt in open_cells else cell


@functools.lru_cache(maxsize=16)  # a run builds its MDP several times (its envs, its scorer): once is enough
def pacman(food_reward: float = 10.0, win_reward: float = 500.0, lose_reward: float = -500.0,
           step_reward: float = -1.0) -> TabularMDP:
    """The maze as a :class:`TabularMDP` (its states and steps: the module's docstring)."""
    maze = layout()
    cells, open_cells = maze["cells"], maze["open"]
    subsets = [tuple(f for f, keep in zip(maze["food"], mask) if keep)
               for mask in itertools.product((True, False), repeat=len(maze["food"]))]
    states = [(p, g, food) for food in subsets if food for p in cells for g in cells if p != g and p not in food]
    states += ["win", "lose"]
    index = {s: i for i, s in enumerate(states)}
    S, A = len(states), len(ACTIONS)
    P = torch.zeros(S, A, S, dtype=torch.float64)
    R = torch.zeros(S, A, S, dtype=torch.float64)
    WIN, LOSE = index["win"], index["lose"]
    for s, (p, g, food) in ((i, st) for i, st in enumerate(states) if isinstance(st, tuple)):
        for a, action in enumerate(ACTIONS):
            p2 = move(p, action, open_cells)
            if p2 == g:
                P[s, a, LOSE], R[s, a, LOSE] = 1.0, step_reward + lose_reward
                continue
            eaten = p2 in food
            left = tuple(f for f in food if f != p2)
            reward = step_reward + (food_reward if eaten else 0.0)
            if not left:
                P[s, a, WIN], R[s, a, WIN] = 1.0, reward + win_reward
                continue
            moves = [g2 for g2 in {move(g, d, open_cells) for d in ACTIONS[:4]} if g2 != g]
            for g2 in moves:
                to = LOSE if g2 == p2 else index[(p2, g2, left)]
                P[s, a, to] += 1.0 / len(moves)
                R[s, a, to] = reward + (lose_reward if to == LOSE else 0.0)
    P[WIN, :, WIN] = P[LOSE, :, LOSE] = 1.0
    terminal = torch.tensor([s in ("win", "lose") for s in states])
    start = torch.zeros(S, dtype=torch.float64)
    start[index[(maze["pacman"], maze["ghost"], maze["food"])]] = 1.0
    return tabular_mdp(states, ACTIONS, P, R, terminal, start, reward_convention="transition", name="pacman")


def pacman_features(mdp: TabularMDP) -> torch.Tensor:
    """The decks' Pac-Man features of each q-state (s, a), ``[S, A, 5]``, read where Pac-Man would be
    after a (INFOB2KI: "can also describe a q-state (s, a) with features"):

    0. 1, a bias;
    1. the maze distance to the ghost (*Module 4*'s f1, "distance to nearest ghost");
    2. the maze distance to the nearest food (f2, "distance to nearest food"; 0 on it);
    3. 1 if the ghost is within 3 squares (f3, "ghosts within 3 squares"; one ghost here);
    4. 1 if the move eats food (INFOB2KI's "action moves closer to food", at its nearest).

    Distances are divided by the maze's longest, so every feature is in [0, 1]; terminal states' are 0."""
    maze = layout()
    distance, open_cells = maze["distance"], maze["open"]
    longest = max(distance.values())
    f = torch.zeros(mdp.num_states, mdp.num_actions, 5, dtype=torch.float64)
    for s, state in enumerate(mdp.states):
        if not isinstance(state, tuple):
            continue
        p, g, food = state
        for a, action in enumerate(mdp.actions):
            p2 = move(p, action, open_cells)
            to_ghost = distance[(p2, g)]
            f[s, a] = torch.tensor([1.0, to_ghost / longest, min(distance[(p2, x)] for x in food) / longest,
                                    float(to_ghost <= 3), float(p2 in food)], dtype=torch.float64)
    return f
