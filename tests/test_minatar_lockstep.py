"""deeprl's pixel games against their MinAtar twins (the ``minatar`` package's game classes), in
lockstep: the same start state (the random parts of each reset copied from deeprl's game into
MinAtar's), the same actions, sticky actions off. Every observation, reward and termination must be
identical on every step of hundreds of episodes."""

import numpy as np
import pytest
import torch
from minatar.environments import asterix, breakout, freeway, seaquest, space_invaders  # the test extra installs minatar
from tensordict import TensorDict

from deeprl.envs.minatar.games import GAMES

pytestmark = pytest.mark.slow

TWINS = {"breakout": breakout.Env, "freeway": freeway.Env, "space_invaders": space_invaders.Env,
         "asterix": asterix.Env, "seaquest": seaquest.Env}


class FreewaySpeeds:
    """Stands in for a Freeway twin's ``numpy`` RandomState: its lane speeds and directions are the
    ones deeprl's copy ``i`` drew (read after deeprl's step, so a crossing's redraw is already in)."""

    def __init__(self, game, i):
        self.game, self.i = game, i

    def randint(self, low, high, size):  # MinAtar: speeds = randint(1, 6, 8)
        return self.game.speed[self.i].abs().numpy().copy()

    def rand(self, size):  # MinAtar: directions = sign(rand(8) - 0.5)
        return np.where(self.game.speed[self.i].numpy() > 0, 0.75, 0.25)


class AsterixSpawns:
    """Stands in for an Asterix twin's ``numpy`` RandomState: each spawn's side, kind and lane are the
    ones deeprl's copy ``i`` drew (read after deeprl's step, which spawned first)."""

    def __init__(self, game, i, twin):
        self.game, self.i, self.twin, self.calls = game, i, twin, 0

    def rand(self):  # MinAtar: moves right = rand() < 1/2, then gold = rand() < 1/3
        self.calls += 1
        drew = self.game.spawn_right if self.calls % 2 else self.game.spawn_gold
        return 0.0 if drew[self.i] else 0.99

    def randint(self, n):  # MinAtar: the lane's index among its empty ones (deeprl's must be one of them)
        empty = [j for j, entity in enumerate(self.twin.entities) if entity is None]
        return empty.index(int(self.game.spawn_lane[self.i]))


class SeaquestSpawns:
    """Stands in for a Seaquest twin's ``numpy`` RandomState for one frame: the draws deeprl's copy ``i``
    made (an enemy's side, kind and row, then a diver's side and row), in MinAtar's order of calls."""

    def __init__(self, game, i):
        self.queue = []
        if game.enemy_drawn[i]:
            self.queue += [0.0 if game.enemy_right[i] else 0.99, 0.0 if game.enemy_is_sub[i] else 0.99, int(game.enemy_row[i])]
        if game.diver_drawn[i]:
            self.queue += [0.0 if game.diver_right[i] else 0.99, int(game.diver_row[i])]

    def rand(self):
        return self.queue.pop(0)

    def randint(self, low, high):
        return self.queue.pop(0)


def before_act(name, game, twin, i):
    """What MinAtar's copy ``i`` draws on this frame, when it must be handed over frame by frame."""
    if name == "seaquest":
        twin.random = SeaquestSpawns(game, i)


def copy_reset(name, game, twin, i):
    """Give MinAtar's fresh game copy ``i``'s random start (the rest of a reset is deterministic)."""
    if name == "breakout":  # which wall the ball starts at
        twin.ball_x, twin.ball_dir = int(game.ball_x[i]), int(game.dir[i])
        twin.last_x = twin.ball_x
    elif name == "freeway":  # the lane speeds
        twin.random = FreewaySpeeds(game, i)
        for lane, speed in enumerate(game.speed[i].tolist()):
            twin.cars[lane][2:4] = [abs(speed), speed]
    elif name == "asterix":  # where entities spawn
        twin.random = AsterixSpawns(game, i, twin)


def play_in_lockstep(name, policy, copies, steps, seed=0):
    """Step ``copies`` deeprl games and as many MinAtar games together; returns every finished
    episode's (return, length). Fails on the first step where the two disagree."""
    game = GAMES[name](copies, "cpu", sticky=0.0)
    game.set_seed(seed)
    twins = [TWINS[name]() for _ in range(copies)]
    minimal = twins[0].minimal_action_set()  # deeprl's action k is MinAtar's minimal_action_set()[k]
    obs = game.reset()["observation"]
    for i, twin in enumerate(twins):
        twin.reset()
        copy_reset(name, game, twin, i)
    rng = np.random.default_rng(seed)
    running, length, returns = np.zeros(copies), np.zeros(copies, dtype=int), []
    for t in range(steps):
        for i, twin in enumerate(twins):
            expected = np.transpose(twin.state(), (2, 0, 1))
            assert np.array_equal(obs[i].numpy(), expected), f"{name}: observation differs at step {t}, copy {i}"
        action = policy(game, rng)
        out = game.step(TensorDict({"action": action}, batch_size=[copies]))["next"]
        reward, terminated = out["reward"].reshape(copies), out["terminated"].reshape(copies)
        for i, twin in enumerate(twins):
            before_act(name, game, twin, i)
            twin_reward, twin_terminal = twin.act(minimal[int(action[i])])
            assert (reward[i].item(), terminated[i].item()) == (twin_reward, twin_terminal), (
                f"{name}: (reward, terminated) differs at step {t}, copy {i}"
            )
        running += reward.numpy()
        length += 1
        obs = out["observation"]
        if terminated.any():
            fresh = game.reset(TensorDict({"_reset": terminated.unsqueeze(-1)}, batch_size=[copies]))
            obs = torch.where(terminated.view(-1, 1, 1, 1), fresh["observation"], obs)
            for i in terminated.nonzero().squeeze(-1).tolist():
                returns.append((running[i], length[i]))
                running[i], length[i] = 0, 0
                twins[i].reset()
                copy_reset(name, game, twins[i], i)
    return returns


def uniform_random(game, rng):
    return torch.as_tensor(rng.integers(len(game.actions), size=game.batch_size[0]))


def follow_the_ball(game, rng):
    """Breakout's paddle chases the ball's column, with a random action 2% of the time: long
    rallies that clear walls (and see them rebuilt), and episodes that still end."""
    chase = torch.where(game.ball_x < game.paddle, 1, torch.where(game.ball_x > game.paddle, 2, 0))
    slip = torch.as_tensor(rng.random(game.batch_size[0]) < 0.02)
    return torch.where(slip, uniform_random(game, rng), chase)


def mostly_up(game, rng):
    """Freeway's chicken goes up 70% of the time, so it crosses often (new lane speeds each time)."""
    return torch.where(torch.as_tensor(rng.random(game.batch_size[0]) < 0.7), 1, uniform_random(game, rng))


def dodge(game, rng):
    """Asterix's player takes a random move among those whose cell no enemy can reach within two
    moves (any move where none is safe): long episodes, deep into the difficulty ramp."""
    moves = {0: (0, 0), 1: (-1, 0), 2: (0, -1), 3: (1, 0), 4: (0, 1)}  # none, left, up, right, down
    safe = []
    for dx, dy in moves.values():
        x, y = (game.x + dx).clamp(0, 9), (game.y + dy).clamp(1, 8)
        lane = y - 1
        ex = game.entity_x[game.rows, lane]
        ahead = torch.where(game.rightward[game.rows, lane], x - ex, ex - x)  # cells the enemy still has to go
        enemy = game.present[game.rows, lane] & ~game.gold[game.rows, lane]
        safe.append(~(enemy & (ahead >= -1) & (ahead <= 2)))
    safe = torch.stack(safe, -1).float() + 1e-3  # every move possible, the safe ones far likelier
    return torch.multinomial(safe, 1, generator=torch.Generator().manual_seed(int(rng.integers(2**31)))).squeeze(-1)


def hunt_divers(game, rng):
    """Seaquest's submarine swims to the first diver in sight, fires now and then, and surfaces with
    its divers when it holds 6 or runs low on oxygen: surfacings, full-crew bonuses and the ramp."""
    d = game.swimmers
    has = d.alive.any(-1)
    first = d.alive.long().argmax(-1)
    tx, ty = d.x[game.rows, first], d.y[game.rows, first]
    chase = torch.where(ty < game.y, 2, torch.where(ty > game.y, 4, torch.where(tx < game.x, 1, 3)))
    wander = uniform_random(game, rng)
    act = torch.where(has, chase, wander)
    act = torch.where(torch.as_tensor(rng.random(game.batch_size[0]) < 0.2), 5, act)  # fire
    home = (game.divers_held >= 6) | ((game.divers_held > 0) & (game.oxygen < 40))
    act = torch.where(home, 2, act)  # up
    return torch.where((game.y == 0) & (game.divers_held <= 0), 4, act)  # down, from the surface


@pytest.mark.parametrize(
    "name, policy, copies, steps, min_episodes",
    [
        ("breakout", uniform_random, 32, 400, 300),
        ("breakout", follow_the_ball, 32, 3000, 300),
        ("space_invaders", uniform_random, 32, 400, 200),
        ("freeway", uniform_random, 40, 2600, 40),
        ("freeway", mostly_up, 100, 2600, 100),
        ("asterix", uniform_random, 64, 400, 150),
        ("asterix", dodge, 32, 3000, 20),
        ("seaquest", uniform_random, 64, 400, 100),
        ("seaquest", hunt_divers, 64, 2000, 64),
    ],
    ids=["breakout-random", "breakout-follow", "space_invaders-random", "freeway-random", "freeway-up",
         "asterix-random", "asterix-dodge", "seaquest-random", "seaquest-divers"],
)
def test_pixel_game_plays_exactly_like_its_minatar_twin(name, policy, copies, steps, min_episodes):
    episodes = play_in_lockstep(name, policy, copies, steps)
    assert len(episodes) >= min_episodes
    returns, lengths = [r for r, _ in episodes], [n for _, n in episodes]
    if policy is follow_the_ball:
        assert max(returns) > 30  # some rally broke a whole wall of 30 bricks and played on into the next
    if policy is dodge:  # long episodes, some deep into the difficulty ramp (a change every 102 frames)
        assert max(lengths) >= 606 and max(returns) > 0, max(lengths)
    if policy is hunt_divers:  # surfacings with divers (an episode outlasts its 200 frames of oxygen) and crew bonuses
        assert max(lengths) >= 400 and max(returns) >= 10, (max(lengths), max(returns))
    if policy is mostly_up:
        assert sum(returns) >= 100  # many crossings, each redrawing the lane speeds
