"""Seaquest, MinAtar's version (Young & Tian, 2019; the rules of minatar 1.0.11 and later, after its
oxygen fix), batched in torch.

Rules. The submarine starts at the surface (row 0), column 5, facing left, with 200 frames of
oxygen. Actions ``none``, ``left``, ``up``, ``right``, ``down``, ``fire``: it moves one cell (rows 0-8;
left and right also turn it), or fires a torpedo from its cell in the way it faces, at most once
every 5 frames. Each frame, in this order:

1. Every ``spawn_speed`` frames (20 at the start) an enemy spawns at the left or right wall (even
   odds), heading inwards, in a row 1-8 drawn uniformly, a submarine with probability 1/3, else a
   shark; none spawns where that row holds an enemy heading the other way. Every 30 frames a diver
   spawns the same way.
2. The submarine acts.
3. Torpedoes move one cell; off the grid they are gone; one in an enemy's cell destroys the first
   such shark, else the first such submarine (+1 each).
4. Divers move one cell every 5 frames; the submarine picks one up by sharing its cell, while it
   carries fewer than 6.
5. Enemy submarines, then enemy bullets, then sharks move (enemies every ``move_speed`` frames, 5 at
   the start; bullets every frame); contact with the submarine ends the episode; an enemy that moves
   into a torpedo's cell is destroyed with it (+1). Every enemy submarine fires a bullet every 10 frames.
6. Below the surface the oxygen falls by one a frame, and at 0 the episode ends. Surfacing with no
   diver ends it; with divers, it refills the oxygen and costs one diver, and with all 6 it pays
   oxygen x 10 / 200 and empties the divers first (so the count goes to -1 there, as in MinAtar).
   Each surfacing also ramps the difficulty: the spawn interval drops by one frame down to 1 and,
   every other time from the second on, the move interval down to 2.

Entities live in lists, as in MinAtar, in the order they appeared: which of two enemies in one cell
a torpedo destroys depends on it. Here each list is a fixed set of slots per copy, kept in that order.

Channels: ``sub_front``, ``sub_back``, ``friendly_bullet``, ``trail`` (the cell each enemy and diver
came from), ``enemy_bullet``, ``enemy_fish``, ``enemy_sub``, ``oxygen_guage`` and ``diver_guage`` (in
row 9) and ``diver``.
"""

from __future__ import annotations

import torch

from deeprl.envs.minatar import SIZE, GridGame

MAX_OXYGEN, START_SPAWN_INTERVAL, DIVER_SPAWN_INTERVAL, START_MOVE_INTERVAL = 200, 20, 30, 5
SHOT_COOL_DOWN, ENEMY_SHOT_INTERVAL, DIVER_MOVE_INTERVAL, DIVERS = 5, 10, 5, 6


class Slots:
    """One of MinAtar's entity lists for N copies: ``capacity`` slots of named ``[N, capacity]`` fields,
    the live ones first, in the order they joined (``length`` counts the slots in use this frame,
    removed ones included until :meth:`compact`)."""

    def __init__(self, n: int, capacity: int, device, fields: tuple[str, ...]):
        self.fields = fields
        for name in fields:
            setattr(self, name, torch.zeros(n, capacity, dtype=torch.long, device=device))
        self.alive = torch.zeros(n, capacity, dtype=torch.bool, device=device)
        self.length = torch.zeros(n, dtype=torch.long, device=device)
        self.rows = torch.arange(n, device=device)

    def append(self, where: torch.Tensor, **values: torch.Tensor) -> None:
        """Add an entity at the end of the list of each copy in ``where``."""
        where = where & (self.length < self.alive.shape[1])  # a full list drops it (never reached)
        n, at = self.rows[where], self.length[where]
        self.alive[n, at] = True
        for name, value in values.items():
            getattr(self, name)[n, at] = value[where]
        self.length = self.length + where.long()

    def clear(self, mask: torch.Tensor) -> None:
        self.alive &= ~mask.unsqueeze(-1)
        self.length = torch.where(mask, 0, self.length)

    def compact(self) -> None:
        """The live entities to the front, in order; the removed ones are gone."""
        order = torch.argsort((~self.alive).long(), dim=1, stable=True)
        for name in ("alive", *self.fields):
            setattr(self, name, getattr(self, name).gather(1, order))
        self.length = self.alive.sum(-1)

    def at(self, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """``[N, capacity]``: live entities in each copy's cell (x, y)."""
        return self.alive & (self.x == x.unsqueeze(-1)) & (self.y == y.unsqueeze(-1))

    def remove_first(self, where: torch.Tensor) -> torch.Tensor:
        """Of each copy's True slots in ``where`` ``[N, capacity]``, remove the first; which copies had one."""
        found = where.any(-1)
        first = where.long().argmax(-1)
        self.alive[self.rows[found], first[found]] = False
        return found


class Seaquest(GridGame):
    channels = ("sub_front", "sub_back", "friendly_bullet", "trail", "enemy_bullet", "enemy_fish", "enemy_sub",
                "oxygen_guage", "diver_guage", "diver")
    actions = ("none", "left", "up", "right", "down", "fire")

    def _init(self, mask: torch.Tensor) -> None:
        N, dev = self.batch_size[0], self.device
        if not hasattr(self, "x"):
            z = torch.zeros(N, dtype=torch.long, device=dev)
            self.x, self.y, self.oxygen, self.divers_held, self.shot_timer = z.clone(), z.clone(), z.clone(), z.clone(), z.clone()
            self.spawn_speed, self.spawn_timer, self.diver_timer = z.clone(), z.clone(), z.clone()
            self.move_speed, self.ramp_index = z.clone(), z.clone()
            self.facing_right, self.surfaced = z.bool(), z.bool()
            self.torpedoes = Slots(N, 8, dev, ("x", "y", "right"))
            self.bullets = Slots(N, 64, dev, ("x", "y", "right"))
            self.sharks = Slots(N, 32, dev, ("x", "y", "right", "timer"))
            self.subs = Slots(N, 32, dev, ("x", "y", "right", "timer", "shot"))
            self.swimmers = Slots(N, 8, dev, ("x", "y", "right", "timer"))  # the divers
            # each frame's spawn draws, per copy (what a lockstep test hands MinAtar's twin)
            self.enemy_drawn, self.enemy_right, self.enemy_is_sub, self.enemy_row = z.bool(), z.bool(), z.bool(), z.clone()
            self.diver_drawn, self.diver_right, self.diver_row = z.bool(), z.bool(), z.clone()
        for name, value in (("x", 5), ("y", 0), ("oxygen", MAX_OXYGEN), ("divers_held", 0), ("shot_timer", 0),
                            ("spawn_speed", START_SPAWN_INTERVAL), ("spawn_timer", START_SPAWN_INTERVAL),
                            ("diver_timer", DIVER_SPAWN_INTERVAL), ("move_speed", START_MOVE_INTERVAL),
                            ("ramp_index", 0), ("facing_right", False), ("surfaced", True)):
            setattr(self, name, torch.where(mask, value, getattr(self, name)))
        for entities in (self.torpedoes, self.bullets, self.sharks, self.subs, self.swimmers):
            entities.clear(mask)

    # ---- 1. spawns ----------------------------------------------------------------------------------
    def _spawn(self) -> None:
        due = self.spawn_timer == 0
        right, is_sub = self.uniform(due) < 1 / 2, self.uniform(due) < 1 / 3
        row = 1 + (self.uniform(due) * 8).long().clamp_max(7)
        blocked = ((self.sharks.alive & (self.sharks.y == row.unsqueeze(-1)) & (self.sharks.right != right.unsqueeze(-1))).any(-1)
                   | (self.subs.alive & (self.subs.y == row.unsqueeze(-1)) & (self.subs.right != right.unsqueeze(-1))).any(-1))
        wall, spawns = torch.where(right, 0, SIZE - 1), due & ~blocked
        self.subs.append(spawns & is_sub, x=wall, y=row, right=right.long(), timer=self.move_speed,
                         shot=torch.full_like(row, ENEMY_SHOT_INTERVAL))
        self.sharks.append(spawns & ~is_sub, x=wall, y=row, right=right.long(), timer=self.move_speed)
        self.enemy_drawn, self.enemy_right, self.enemy_is_sub, self.enemy_row = due, right, is_sub, row
        self.spawn_timer = torch.where(due, self.spawn_speed, self.spawn_timer)

        due = self.diver_timer == 0
        right = self.uniform(due) < 1 / 2
        row = 1 + (self.uniform(due) * 8).long().clamp_max(7)
        self.swimmers.append(due, x=torch.where(right, 0, SIZE - 1), y=row, right=right.long(),
                             timer=torch.full_like(row, DIVER_MOVE_INTERVAL))
        self.diver_drawn, self.diver_right, self.diver_row = due, right, row
        self.diver_timer = torch.where(due, DIVER_SPAWN_INTERVAL, self.diver_timer)

    # ---- 3.-5. the entities, each list in MinAtar's order (from its last entity to its first) -------
    def _torpedoes(self) -> torch.Tensor:
        t, reward = self.torpedoes, torch.zeros(self.batch_size[0], device=self.device)
        for s in reversed(range(int(t.length.max()))):
            live = t.alive[:, s]
            t.x[:, s] += torch.where(t.right[:, s] == 1, 1, -1) * live
            live &= (t.x[:, s] >= 0) & (t.x[:, s] < SIZE)
            t.alive[:, s] = live
            x, y = t.x[:, s], t.y[:, s]
            hit = self.sharks.remove_first(self.sharks.at(x, y) & live.unsqueeze(-1))
            hit |= self.subs.remove_first(self.subs.at(x, y) & (live & ~hit).unsqueeze(-1))
            t.alive[:, s] &= ~hit
            reward += hit
        return reward

    def _divers(self) -> None:
        d = self.swimmers
        for s in reversed(range(int(d.length.max()))):
            live = d.alive[:, s]
            taken = live & (d.x[:, s] == self.x) & (d.y[:, s] == self.y) & (self.divers_held < DIVERS)
            self.divers_held += taken
            live &= ~taken
            moves = live & (d.timer[:, s] == 0)
            d.timer[:, s] = torch.where(moves, DIVER_MOVE_INTERVAL, d.timer[:, s] - live.long())
            d.x[:, s] += torch.where(d.right[:, s] == 1, 1, -1) * moves
            inside = (d.x[:, s] >= 0) & (d.x[:, s] < SIZE)
            caught = moves & inside & (d.x[:, s] == self.x) & (d.y[:, s] == self.y) & (self.divers_held < DIVERS)
            self.divers_held += caught
            d.alive[:, s] = live & ~(moves & ~inside) & ~caught

    def _enemies(self, enemies: Slots, shoots: bool) -> tuple[torch.Tensor, torch.Tensor]:
        """Sharks or submarines: (reward, terminated)."""
        reward = torch.zeros(self.batch_size[0], device=self.device)
        terminated = torch.zeros(self.batch_size[0], dtype=torch.bool, device=self.device)
        for s in reversed(range(int(enemies.length.max()))):
            live = enemies.alive[:, s]
            terminated |= live & (enemies.x[:, s] == self.x) & (enemies.y[:, s] == self.y)
            moves = live & (enemies.timer[:, s] == 0)
            enemies.timer[:, s] = torch.where(moves, self.move_speed, enemies.timer[:, s] - live.long())
            enemies.x[:, s] += torch.where(enemies.right[:, s] == 1, 1, -1) * moves
            x, y = enemies.x[:, s], enemies.y[:, s]
            gone = moves & ((x < 0) | (x >= SIZE))
            rams = moves & ~gone & (x == self.x) & (y == self.y)
            terminated |= rams
            hit = self.torpedoes.remove_first(self.torpedoes.at(x, y) & (moves & ~gone & ~rams).unsqueeze(-1))
            enemies.alive[:, s] = live & ~gone & ~hit
            reward += hit
            if shoots:  # MinAtar's submarine fires on its timer even on the frame it is destroyed
                fires = live & (enemies.shot[:, s] == 0)
                enemies.shot[:, s] = torch.where(fires, ENEMY_SHOT_INTERVAL, enemies.shot[:, s] - live.long())
                self.bullets.append(fires, x=x, y=y, right=enemies.right[:, s])
        return reward, terminated

    def _enemy_bullets(self) -> torch.Tensor:
        b = self.bullets
        here = lambda: b.alive & (b.x == self.x.unsqueeze(-1)) & (b.y == self.y.unsqueeze(-1))  # noqa: E731
        terminated = here().any(-1)
        b.x += torch.where(b.right == 1, 1, -1) * b.alive
        b.alive &= (b.x >= 0) & (b.x < SIZE)
        return terminated | here().any(-1)

    # ---- 6. oxygen, surfacing, the ramp -------------------------------------------------------------
    def _breathe(self) -> tuple[torch.Tensor, torch.Tensor]:
        terminated = self.oxygen <= 0
        below = self.y > 0
        self.oxygen = self.oxygen - below.long()
        arriving = ~below & ~self.surfaced
        self.surfaced = ~below
        terminated |= arriving & (self.divers_held == 0)
        surfaces = arriving & (self.divers_held != 0)
        full = surfaces & (self.divers_held == DIVERS)
        reward = torch.where(full, self.oxygen * 10 // MAX_OXYGEN, 0).float()
        self.divers_held = torch.where(full, 0, self.divers_held) - surfaces.long()
        self.oxygen = torch.where(surfaces, MAX_OXYGEN, self.oxygen)
        ramps = surfaces & ((self.spawn_speed > 1) | (self.move_speed > 2))
        self.move_speed -= (ramps & (self.move_speed > 2) & (self.ramp_index % 2 == 1)).long()
        self.spawn_speed -= (ramps & (self.spawn_speed > 1)).long()
        self.ramp_index += ramps.long()
        return reward, terminated

    def _advance(self, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        self._spawn()
        fire = (action == 5) & (self.shot_timer == 0)
        self.torpedoes.append(fire, x=self.x, y=self.y, right=self.facing_right.long())
        self.shot_timer = torch.where(fire, SHOT_COOL_DOWN, self.shot_timer)
        left, right = action == 1, action == 3
        self.x = torch.where(left, (self.x - 1).clamp_min(0), torch.where(right, (self.x + 1).clamp_max(SIZE - 1), self.x))
        self.facing_right = torch.where(left, False, torch.where(right, True, self.facing_right))
        self.y = torch.where(action == 2, (self.y - 1).clamp_min(0), torch.where(action == 4, (self.y + 1).clamp_max(8), self.y))

        reward = self._torpedoes()
        self._divers()
        sub_reward, terminated = self._enemies(self.subs, shoots=True)
        terminated |= self._enemy_bullets()
        shark_reward, rammed = self._enemies(self.sharks, shoots=False)
        for timer in ("spawn_timer", "diver_timer", "shot_timer"):
            setattr(self, timer, (getattr(self, timer) - 1).clamp_min(0))
        surface_reward, suffocated = self._breathe()
        for entities in (self.torpedoes, self.bullets, self.sharks, self.subs, self.swimmers):
            entities.compact()
        return reward + sub_reward + shark_reward + surface_reward, terminated | rammed | suffocated

    def _render(self) -> torch.Tensor:
        obs = self.grid()
        c = self.channels.index
        self.paint(obs, "sub_front", self.y, self.x)
        self.paint(obs, "sub_back", self.y, self.x + torch.where(self.facing_right, -1, 1))
        cols = torch.arange(SIZE, device=self.device)
        obs[:, c("oxygen_guage"), SIZE - 1] = cols < (self.oxygen.clamp_min(0) * 10 // MAX_OXYGEN).unsqueeze(-1)
        obs[:, c("diver_guage"), SIZE - 1] = (cols >= (SIZE - 1 - self.divers_held).unsqueeze(-1)) & (cols < SIZE - 1)
        for entities, channel in ((self.torpedoes, "friendly_bullet"), (self.bullets, "enemy_bullet"),
                                  (self.sharks, "enemy_fish"), (self.subs, "enemy_sub"), (self.swimmers, "diver")):
            n, s = entities.alive.nonzero(as_tuple=True)
            x, y = entities.x[n, s], entities.y[n, s]
            obs[n, c(channel), y, x] = True
            if channel in ("enemy_fish", "enemy_sub", "diver"):
                back = x - torch.where(entities.right[n, s] == 1, 1, -1)
                inside = (back >= 0) & (back < SIZE)
                obs[n[inside], c("trail"), y[inside], back[inside]] = True
        return obs
