"""The course's environments as :class:`~deeprl.envs.mdp.TabularMDP` definitions.

Each builder takes the decks' numbers as defaults; ``deeprl.config.envs.COURSE`` registers them
under the CLI's env names (``COURSE_MDPS`` here). Reward convention per env (see :mod:`deeprl.envs.mdp`):

==============  ============  ==================================================================
env             convention    source
==============  ============  ==================================================================
gridworld       state         R&N's 4x3 world; CSE 478 Robot Autonomy's value iteration
chain           transition    Module 4's Q-learning example (4.4): A -> B -> C, +10 on reaching C
five_state      transition    INFOB2KI's direct evaluation / TD: the A-E cross, exits at A and D
recycling       transition    INFOB2KI's recycling robot (Sutton & Barto ex. 3.3), continuing
bandit10        transition    Pardo's 10-armed bandit: one state, one pull per episode
pacman          transition    Module 4's / INFOB2KI's Pac-Man: a 5x3 maze, 3 food, one random ghost
goal_grid       transition    Pardo deck's Q-learning example: a 3x2 grid, +100 on entering the goal
three_policies  transition    Pardo deck's three-policy MDP: 0 -> 1/2 -> 3/4 -> 5, policies score 3, 12, -988
frozenlake      transition    Gymnasium FrozenLake-v1 from its transition table
cliffwalking    transition    Gymnasium CliffWalking-v1 from its transition table
taxi            transition    Gymnasium Taxi-v4 from its transition table
==============  ============  ==================================================================
"""

from __future__ import annotations

import functools
from typing import Callable

import torch

from deeprl.config.course import check_at_least, check_frozenlake, check_gridworld, check_probability, check_recycling, grid_cells
from deeprl.config.envs import COURSE
from deeprl.envs.mdp import TabularMDP, tabular_mdp
from deeprl.envs.pacman import pacman  # noqa: F401 (registered in COURSE by its name here)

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
    start: tuple[int, int] | str = (1, 1),
) -> TabularMDP:
    """The 4x3 world: wall at (2,2), terminals (4,3)=+1 and (4,2)=-1, start (1,1).

    An action goes where intended with probability ``1 - noise`` and slips to each
    perpendicular side with ``noise / 2``; bumping into a wall or the edge stays put. Rewards
    follow the ``"state"`` convention: R(s) = ``living_reward`` in non-terminal cells, and a
    terminal's reward is its utility. States are named by (column, row) with (1,1) bottom-left.
    ``start="any"`` starts episodes uniformly in the non-terminal cells ("exploring starts").
    """
    check_gridworld(noise, start, width, height, walls)
    terminals = {(4, 3): 1.0, (4, 2): -1.0} if terminals is None else terminals
    cells = grid_cells(width, height, walls)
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
    if start == "any":
        start_dist[~terminal] = 1.0 / int((~terminal).sum())
    else:
        start_dist[index[tuple(start)]] = 1.0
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


def chain(length: int = 3, goal_reward: float = 10.0, step_reward: float = 0.0) -> TabularMDP:
    """A -> B -> C: ``length`` states in a row, actions left/right, ``goal_reward`` on reaching the
    last one (terminal). Moving left from the first state stays put. Transition rewards."""
    check_at_least("length", length, 2)
    states = tuple(chr(ord("A") + i) if length <= 26 else f"s{i}" for i in range(length))
    actions = ("left", "right")
    P = torch.zeros(length, 2, length, dtype=torch.float64)
    R = torch.zeros(length, 2, length, dtype=torch.float64)
    for s in range(length - 1):
        P[s, 0, max(s - 1, 0)] = 1.0
        P[s, 1, s + 1] = 1.0
    R[:, :, :] = step_reward
    R[:, :, length - 1] = goal_reward
    P[length - 1, :, length - 1] = 1.0
    terminal = torch.zeros(length, dtype=torch.bool)
    terminal[-1] = True
    return tabular_mdp(states, actions, P, R, terminal, reward_convention="transition", name="chain")


def five_state(
    step_reward: float = -1.0, exit_a: float = -10.0, exit_d: float = 10.0, slip_to_a: float = 0.25
) -> TabularMDP:
    """The A-E cross of the direct-evaluation and TD examples (*INFOB2KI Artificial Intelligence: Reinforcement learning*, slides 18-24)::

            A
        B   C   D
            E

    Moves north/south/east/west along the cross (off the cross: stay put) cost ``step_reward``;
    the exit states A and D offer "exit" alone (the deck's action sets, ``allowed``): the episode ends
    (terminal ``x``) with ``exit_a`` / ``exit_d``. East from C slips north to A with ``slip_to_a`` (the episodes show
    C -> D three times and C -> A once). The deck's policy: B east, C east, E north, A/D exit.
    """
    check_probability("slip_to_a", slip_to_a)
    states = ("A", "B", "C", "D", "E", "x")
    actions = ("north", "south", "east", "west", "exit")
    where = {"A": (1, 2), "B": (0, 1), "C": (1, 1), "D": (2, 1), "E": (1, 0)}
    at = {cell: name for name, cell in where.items()}
    step = {"north": (0, 1), "south": (0, -1), "east": (1, 0), "west": (-1, 0), "exit": (0, 0)}
    idx = {name: i for i, name in enumerate(states)}
    P = torch.zeros(6, 5, 6, dtype=torch.float64)
    R = torch.zeros(6, 5, 6, dtype=torch.float64)
    for name, (x, y) in where.items():
        s = idx[name]
        for a, action in enumerate(actions):
            if name in ("A", "D"):
                P[s, a, idx["x"]] = 1.0
                R[s, a, idx["x"]] = exit_a if name == "A" else exit_d
                continue
            dx, dy = step[action]
            to = idx[at.get((x + dx, y + dy), name)]
            R[s, a, :] = step_reward
            if name == "C" and action == "east":
                P[s, a, to] += 1.0 - slip_to_a
                P[s, a, idx["A"]] += slip_to_a
            else:
                P[s, a, to] = 1.0
    P[idx["x"], :, idx["x"]] = 1.0
    terminal = torch.tensor([name == "x" for name in states])
    start = torch.tensor([0.0, 0.5, 0.0, 0.0, 0.5, 0.0], dtype=torch.float64)  # episodes start at B or E
    # the deck's action sets: "exit" alone in A and D (and the terminal), the four moves elsewhere
    allowed = torch.tensor([[name in ("A", "D", "x")] * 4 for name in states]) ^ True
    allowed = torch.cat([allowed, ~allowed[:, :1]], -1)
    return tabular_mdp(states, actions, P, R, terminal, start, reward_convention="transition", name="five_state",
                       allowed=allowed)


def goal_grid(goal_reward: float = 100.0) -> TabularMDP:
    """The 3x2 grid of Bryan Pardo's Q-learning example (after Mitchell's *Machine Learning*, ch. 13),
    over which the reward spreads back::

        B  D  G
        A  C  E

    Deterministic moves north/south/east/west (off the grid: stay put), ``goal_reward`` on entering the
    goal G (terminal), 0 for every other move; episodes start at A. The deck names three cells by their
    updates, Q(D, East) = alpha 100, Q(C, North) = alpha^2 gamma 100 and Q(A, East) = alpha^3 gamma^2 100,
    which puts D west of G, C south of D and A west of C; B and E are named here. Transition rewards."""
    where = {"A": (1, 1), "C": (2, 1), "E": (3, 1), "B": (1, 2), "D": (2, 2), "G": (3, 2)}
    states = tuple(where)
    at = {cell: name for name, cell in where.items()}
    actions = ("north", "south", "east", "west")
    step = {"north": (0, 1), "south": (0, -1), "east": (1, 0), "west": (-1, 0)}
    S, A = len(states), len(actions)
    P = torch.zeros(S, A, S, dtype=torch.float64)
    R = torch.zeros(S, A, S, dtype=torch.float64)
    goal = states.index("G")
    for s, name in enumerate(states):
        x, y = where[name]
        for a, action in enumerate(actions):
            to = states.index(at.get((x + step[action][0], y + step[action][1]), name)) if s != goal else goal
            P[s, a, to] = 1.0
    R[:, :, goal] = goal_reward
    R[goal] = 0.0
    terminal = torch.tensor([s == goal for s in range(S)])
    return tabular_mdp(states, actions, P, R, terminal, reward_convention="transition", name="goal_grid")


def three_policies() -> TabularMDP:
    """The MDP of Bryan Pardo's *Reinforcement Learning*, slides "Policies" and "Comparing Policies".

    From 0, ``up`` goes to 1 (+1) and ``down`` to 2 (+2); from 1, ``up`` goes to 3 (+1) and ``down``
    to 4 (+1); 2 goes on to 4 (-1000), 3 to 5 (+1) and 4 to 5 (+10), whichever the action; 5 ends
    the episode. Three policies, as the deck counts them: 0 -> 1 -> 3 -> 5 scores 3, 0 -> 1 -> 4 -> 5
    scores 12 and 0 -> 2 -> 4 -> 5 scores -988. Greedy on the first reward alone (+2) picks the worst."""
    UP, DOWN = 0, 1
    edges = {(0, UP): (1, 1.0), (0, DOWN): (2, 2.0), (1, UP): (3, 1.0), (1, DOWN): (4, 1.0),
             (2, UP): (4, -1000.0), (2, DOWN): (4, -1000.0), (3, UP): (5, 1.0), (3, DOWN): (5, 1.0),
             (4, UP): (5, 10.0), (4, DOWN): (5, 10.0)}
    P = torch.zeros(6, 2, 6, dtype=torch.float64)
    R = torch.zeros(6, 2, 6, dtype=torch.float64)
    for (s, a), (to, reward) in edges.items():
        P[s, a, to], R[s, a, to] = 1.0, reward
    P[5, :, 5] = 1.0
    terminal = torch.tensor([s == 5 for s in range(6)])
    return tabular_mdp(tuple(range(6)), ("up", "down"), P, R, terminal, reward_convention="transition",
                       name="three_policies")


FIVE_STATE_POLICY = {"A": "exit", "B": "east", "C": "east", "D": "exit", "E": "north", "x": "exit"}


def recycling_robot(
    alpha: float = 0.8, beta: float = 0.4, r_search: float = 2.0, r_wait: float = 1.0, r_rescue: float = -3.0
) -> TabularMDP:
    """The recycling robot (*INFOB2KI Artificial Intelligence: Reinforcement learning*, slide 13):
    battery ``high`` or ``low``; search, wait, recharge.

    Searching from high stays high with ``alpha`` (else low), earning ``r_search``; searching from
    low stays low with ``beta``, else the battery dies and the robot is rescued (``r_rescue``,
    back to high). Waiting earns ``r_wait`` and keeps the level; recharging goes to high for 0.
    The deck's action sets: A(high) = {search, wait}, A(low) = {search, wait, recharge}. Planners and
    the tabular learners choose within them; an agent that ignores them (a deep agent reads only the
    observation) and recharges a full battery stays high, for 0. A continuing task: no terminal
    state, so use gamma < 1 and a time limit.
    """
    check_recycling(alpha, beta)
    HIGH, LOW = 0, 1
    SEARCH, WAIT, RECHARGE = 0, 1, 2
    P = torch.zeros(2, 3, 2, dtype=torch.float64)
    R = torch.zeros(2, 3, 2, dtype=torch.float64)
    P[HIGH, SEARCH, HIGH], P[HIGH, SEARCH, LOW] = alpha, 1 - alpha
    R[HIGH, SEARCH, :] = r_search
    P[LOW, SEARCH, LOW], P[LOW, SEARCH, HIGH] = beta, 1 - beta
    R[LOW, SEARCH, LOW], R[LOW, SEARCH, HIGH] = r_search, r_rescue
    P[HIGH, WAIT, HIGH] = P[LOW, WAIT, LOW] = 1.0
    R[:, WAIT, :] = r_wait
    P[HIGH, RECHARGE, HIGH] = P[LOW, RECHARGE, HIGH] = 1.0
    allowed = torch.tensor([[True, True, False], [True, True, True]])  # A(high): no recharge
    return tabular_mdp(("high", "low"), ("search", "wait", "recharge"), P, R,
                       reward_convention="transition", name="recycling", allowed=allowed)


def bandit(k: int = 10, means_seed: int = 0, reward_std: float = 1.0, mean_std: float = 1.0) -> TabularMDP:
    """A k-armed bandit as a one-state MDP: pulling arm a ends the episode with a reward
    ~ N(q*(a), reward_std^2); the true values q*(a) ~ N(0, mean_std^2) are drawn from ``means_seed``.
    (The testbed over many bandits at once is :func:`deeprl.tabular.bandit_testbed`.)"""
    check_at_least("k", k, 1)
    q_star = mean_std * torch.randn(k, generator=torch.Generator().manual_seed(means_seed), dtype=torch.float64)
    P = torch.zeros(2, k, 2, dtype=torch.float64)
    P[:, :, 1] = 1.0
    R = torch.zeros(2, k, 2, dtype=torch.float64)
    R[0, :, 1] = q_star
    return tabular_mdp(("pull", "done"), tuple(f"arm{a}" for a in range(k)), P, R, [False, True],
                       reward_convention="transition", name="bandit", reward_std=reward_std)


@functools.lru_cache(maxsize=16)  # reading Taxi's 3,000 table rows takes a third of a second
def from_gymnasium(env_id: str, name: str | None = None, **make_kwargs) -> TabularMDP:
    """Import a Gymnasium toy-text env (FrozenLake, CliffWalking, Taxi) from its table ``P``.

    Transition rewards; a state is terminal when Gymnasium's ``done`` flag marks every entry
    into it. Grid envs name states by (column, row) with (1, 1) bottom-left, as the decks do.
    """
    import gymnasium as gym

    env = gym.make(env_id, **make_kwargs).unwrapped
    S, A = env.observation_space.n, env.action_space.n
    P = torch.zeros(S, A, S, dtype=torch.float64)
    R = torch.zeros(S, A, S, dtype=torch.float64)
    enters_done = torch.zeros(S, dtype=torch.bool)
    for s, by_action in env.P.items():
        for a, outcomes in by_action.items():
            for prob, s_next, reward, done in outcomes:
                P[s, a, int(s_next)] += prob
                R[s, a, int(s_next)] = reward
                enters_done[int(s_next)] |= bool(done)
    for s in enters_done.nonzero().squeeze(-1).tolist():
        P[s] = 0.0  # absorbing (Gymnasium lists moves out of the goal; the episode has ended)
        P[s, :, s] = 1.0
    shape = {"FrozenLake": lambda: env.desc.shape, "CliffWalking": lambda: env.shape}.get(env_id.split("-")[0], lambda: None)()
    if shape is not None and shape[0] * shape[1] == S:
        rows, cols = shape
        states = tuple((s % cols + 1, rows - s // cols) for s in range(S))
    else:
        states = tuple(range(S))
    actions = {
        "FrozenLake": ("left", "down", "right", "up"),
        "CliffWalking": ("up", "right", "down", "left"),
        "Taxi": ("south", "north", "east", "west", "pickup", "dropoff"),
    }.get(env_id.split("-")[0], tuple(f"a{a}" for a in range(A)))
    start = torch.as_tensor(env.initial_state_distrib, dtype=torch.float64)
    name = name or env_id.split("-")[0].lower()
    env.close()
    return tabular_mdp(states, actions, P, R, enters_done, start, reward_convention="transition", name=name)


def frozenlake(map_name: str = "4x4", is_slippery: bool = True) -> TabularMDP:
    check_frozenlake(map_name)
    return from_gymnasium("FrozenLake-v1", "frozenlake", map_name=map_name, is_slippery=is_slippery)


def cliffwalking(is_slippery: bool = False) -> TabularMDP:
    return from_gymnasium("CliffWalking-v1", "cliffwalking", is_slippery=is_slippery)


def taxi(is_rainy: bool = False, fickle_passenger: bool = False) -> TabularMDP:
    return from_gymnasium("Taxi-v4", "taxi", is_rainy=is_rainy, fickle_passenger=fickle_passenger)


# CLI env name -> MDP builder (its keyword arguments are the env config's keys), as deeprl.config.envs.COURSE
# registers them.
COURSE_MDPS: dict[str, Callable[..., TabularMDP]] = {name: globals()[builder] for name, builder in COURSE.items()}
