"""Asterix, MinAtar's version (Young & Tian, 2019), batched in torch.

Rules. The player starts at row 5, column 5 and moves one cell per step in the four directions
(actions ``none``, ``left``, ``up``, ``right``, ``down``), between rows 1 and 8 and inside the
walls. Rows 1-8 are eight lanes; each holds at most one entity, an enemy or gold, moving one cell
sideways every ``move_speed`` frames (5 at the start) and gone past the far wall. Every
``spawn_speed`` frames (10 at the start) an entity spawns: from the left wall moving right or from
the right wall moving left (even odds), gold with probability 1/3, in a lane drawn uniformly from
the empty ones (none spawns when every lane is full, though the draws are made). Each frame:
spawn if due; the player moves; the entity in the player's cell is collected (gold: +1, it is
gone) or ends the episode (an enemy); then, if the entities are due to move, they move, and the
same check runs in the player's cell again.

Difficulty ramp: every 102 frames (a timer of 100 counts down through 0 to -1, and the change takes
a frame) the spawn interval drops by one frame down to 1, and on every other change, from the second
on, the move interval too, down to 1.

Channels: ``player``, ``enemy``, ``trail`` (the cell each entity came from, so one frame shows its
direction) and ``gold``.
"""

from __future__ import annotations

import torch

from deeprl.envs.minatar import SIZE, GridGame

LANES, RAMP_INTERVAL, START_SPAWN_INTERVAL, START_MOVE_INTERVAL = 8, 100, 10, 5


class Asterix(GridGame):
    channels = ("player", "enemy", "trail", "gold")
    actions = ("none", "left", "up", "right", "down")

    def _init(self, mask: torch.Tensor) -> None:
        N, dev = self.batch_size[0], self.device
        if not hasattr(self, "x"):
            z = torch.zeros(N, dtype=torch.long, device=dev)
            self.x, self.y = z.clone(), z.clone()
            self.spawn_speed, self.spawn_timer, self.move_speed, self.move_timer = z.clone(), z.clone(), z.clone(), z.clone()
            self.ramp_timer, self.ramp_index = z.clone(), z.clone()
            lanes = torch.zeros(N, LANES, dtype=torch.long, device=dev)
            self.entity_x, self.present = lanes.clone(), lanes.bool()  # lane i is row i + 1
            self.rightward, self.gold = lanes.bool(), lanes.bool()
            # the last spawn's draws, per copy: its lane (-1: none spawned), direction and kind
            self.spawn_lane, self.spawn_right, self.spawn_gold = z - 1, z.bool(), z.bool()
            self.lanes = torch.arange(LANES, device=dev)
        self.x, self.y = torch.where(mask, 5, self.x), torch.where(mask, 5, self.y)
        self.spawn_speed = torch.where(mask, START_SPAWN_INTERVAL, self.spawn_speed)
        self.spawn_timer = torch.where(mask, START_SPAWN_INTERVAL, self.spawn_timer)
        self.move_speed = torch.where(mask, START_MOVE_INTERVAL, self.move_speed)
        self.move_timer = torch.where(mask, START_MOVE_INTERVAL, self.move_timer)
        self.ramp_timer = torch.where(mask, RAMP_INTERVAL, self.ramp_timer)
        self.ramp_index = torch.where(mask, 0, self.ramp_index)
        self.present &= ~mask.unsqueeze(-1)

    def _spawn(self, due: torch.Tensor) -> None:
        """Where ``due``: draw a side, a kind and an empty lane, and place the entity at its wall."""
        right = self.uniform(due) < 1 / 2
        gold = self.uniform(due) < 1 / 3
        empty = ~self.present
        places = due & empty.any(-1)
        count = empty.sum(-1)
        k = (self.uniform(places) * count).long().clamp_max((count - 1).clamp_min(0))  # the k-th empty lane
        lane = ((empty.cumsum(-1) == (k + 1).unsqueeze(-1)) & empty).long().argmax(-1)
        self.spawn_lane = torch.where(places, lane, torch.where(due, -1, self.spawn_lane))
        self.spawn_right = torch.where(due, right, self.spawn_right)
        self.spawn_gold = torch.where(due, gold, self.spawn_gold)
        slot = places.unsqueeze(-1) & (self.lanes == lane.unsqueeze(-1))
        self.present |= slot
        self.entity_x = torch.where(slot, torch.where(right, 0, SIZE - 1).unsqueeze(-1), self.entity_x)
        self.rightward = torch.where(slot, right.unsqueeze(-1), self.rightward)
        self.gold = torch.where(slot, gold.unsqueeze(-1), self.gold)

    def _meet(self) -> tuple[torch.Tensor, torch.Tensor]:
        """The entity in the player's cell: gold is collected (+1, gone), an enemy ends the episode."""
        lane = self.y - 1  # the player's rows 1-8 are lanes 0-7
        here = self.present[self.rows, lane] & (self.entity_x[self.rows, lane] == self.x)
        gold = here & self.gold[self.rows, lane]
        self.present[self.rows[gold], lane[gold]] = False
        return gold.float(), here & ~gold

    def _advance(self, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        due = self.spawn_timer == 0
        if due.any():
            self._spawn(due)
        self.spawn_timer = torch.where(due, self.spawn_speed, self.spawn_timer)

        self.x = torch.where(action == 1, (self.x - 1).clamp_min(0), torch.where(action == 3, (self.x + 1).clamp_max(SIZE - 1), self.x))
        self.y = torch.where(action == 2, (self.y - 1).clamp_min(1), torch.where(action == 4, (self.y + 1).clamp_max(LANES), self.y))
        reward, terminated = self._meet()

        moves = self.move_timer == 0
        self.move_timer = torch.where(moves, self.move_speed, self.move_timer)
        step = torch.where(self.rightward, 1, -1) * moves.unsqueeze(-1)
        self.entity_x = self.entity_x + step * self.present
        self.present &= (self.entity_x >= 0) & (self.entity_x < SIZE)
        gold, enemy = self._meet()
        reward, terminated = reward + gold * moves, terminated | (enemy & moves)

        self.spawn_timer, self.move_timer = self.spawn_timer - 1, self.move_timer - 1

        # The difficulty ramp, while either interval can still shrink.
        ramping = (self.spawn_speed > 1) | (self.move_speed > 1)
        counting = ramping & (self.ramp_timer >= 0)
        changes = ramping & ~counting
        self.ramp_timer = torch.where(counting, self.ramp_timer - 1, torch.where(changes, RAMP_INTERVAL, self.ramp_timer))
        faster_moves = changes & (self.move_speed > 1) & (self.ramp_index % 2 == 1)
        self.move_speed = torch.where(faster_moves, self.move_speed - 1, self.move_speed)
        self.spawn_speed = torch.where(changes & (self.spawn_speed > 1), self.spawn_speed - 1, self.spawn_speed)
        self.ramp_index = torch.where(changes, self.ramp_index + 1, self.ramp_index)
        return reward, terminated

    def _render(self) -> torch.Tensor:
        obs = self.grid()
        c = self.channels.index
        self.paint(obs, "player", self.y, self.x)
        rows = (self.lanes + 1).expand_as(self.entity_x)
        n, lane = self.present.nonzero(as_tuple=True)
        x, row = self.entity_x[n, lane], rows[n, lane]
        obs[n, c("gold"), row, x] = self.gold[n, lane]
        obs[n, c("enemy"), row, x] = ~self.gold[n, lane]
        back = x - torch.where(self.rightward[n, lane], 1, -1)
        inside = (back >= 0) & (back < SIZE)
        obs[n[inside], c("trail"), row[inside], back[inside]] = True
        return obs
