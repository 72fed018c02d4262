"""Breakout, MinAtar's version (Young & Tian, 2019), batched in torch.

Rules. The paddle starts in column 4 and moves along the bottom row (row 9), one column per step (actions ``none``,
``left``, ``right``; the walls stop it). Three rows of bricks fill rows 1-3. The ball starts in
row 3 at the left or the right wall (chosen at random), heading down and away from that wall, and
moves one cell diagonally per step:

* at a side wall it bounces (its horizontal direction flips, and it stays inside the grid);
* at the ceiling it bounces down;
* into a brick: the brick breaks, reward +1, the ball bounces back vertically and stays in the
  row it came from; at most one brick per step, and none on a step right after one that touched
  a brick (the ball then passes into the brick's cell);
* into the bottom row: if the paddle is under where the ball was, it bounces straight back up;
  if the paddle is where the ball is arriving, it bounces up and its horizontal direction flips;
  either way it stays in the row above. Otherwise the ball is lost and the episode terminates.
  When the last brick is gone, a new wall of three rows appears as the ball reaches the bottom.

Every other step pays 0. No difficulty ramp (MinAtar's Breakout has none). Channels: ``paddle``,
``ball``, ``trail`` (the ball's previous cell, so one frame shows its direction) and ``brick``.
"""

from __future__ import annotations

import torch

from deeprl.envs.minatar import SIZE, GridGame

# Directions: 0 up-left, 1 up-right, 2 down-right, 3 down-left.
DX = torch.tensor([-1, 1, 1, -1])
DY = torch.tensor([-1, -1, 1, 1])
FLIP_X = torch.tensor([1, 0, 3, 2])  # side wall
FLIP_Y = torch.tensor([3, 2, 1, 0])  # ceiling, brick, paddle under the old cell
FLIP_XY = torch.tensor([2, 3, 0, 1])  # paddle hit with the ball's new cell


class Breakout(GridGame):
    channels = ("paddle", "ball", "trail", "brick")
    actions = ("none", "left", "right")

    def _init(self, mask: torch.Tensor) -> None:
        N, dev = self.batch_size[0], self.device
        if not hasattr(self, "paddle"):
            z = torch.zeros(N, dtype=torch.long, device=dev)
            self.paddle, self.ball_x, self.ball_y, self.dir = z.clone(), z.clone(), z.clone(), z.clone()
            self.last_x, self.last_y = z.clone(), z.clone()
            self.strike = torch.zeros(N, dtype=torch.bool, device=dev)
            self.bricks = torch.zeros(N, SIZE, SIZE, dtype=torch.bool, device=dev)
            self.tables = [t.to(dev) for t in (DX, DY, FLIP_X, FLIP_Y, FLIP_XY)]
        right_wall = self.randint(2, mask).bool()
        m = mask
        self.ball_x = torch.where(m, torch.where(right_wall, SIZE - 1, 0), self.ball_x)
        self.ball_y = torch.where(m, 3, self.ball_y)
        self.dir = torch.where(m, torch.where(right_wall, 3, 2), self.dir)
        self.last_x, self.last_y = torch.where(m, self.ball_x, self.last_x), torch.where(m, self.ball_y, self.last_y)
        self.paddle = torch.where(m, 4, self.paddle)  # MinAtar starts the paddle in column 4
        self.strike = self.strike & ~m
        fresh = m.nonzero().squeeze(-1)
        self.bricks[fresh] = False
        self.bricks[fresh, 1:4] = True

    def _advance(self, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        dx, dy, flip_x, flip_y, flip_xy = self.tables
        move = (action == 2).long() - (action == 1).long()
        self.paddle = (self.paddle + move).clamp(0, SIZE - 1)

        d = self.dir
        new_x, new_y = self.ball_x + dx[d], self.ball_y + dy[d]
        side = (new_x < 0) | (new_x > SIZE - 1)
        new_x = new_x.clamp(0, SIZE - 1)
        d = torch.where(side, flip_x[d], d)

        ceiling = new_y < 0
        new_y = new_y.clamp_min(0)
        brick_cell = (self.rows, new_y.clamp_max(SIZE - 1), new_x)
        hits_brick = ~ceiling & self.bricks[brick_cell]
        breaks = hits_brick & ~self.strike
        self.bricks[brick_cell] = self.bricks[brick_cell] & ~breaks  # no data-dependent indexing: no sync
        d = torch.where(ceiling, flip_y[d], d)
        d = torch.where(breaks, flip_y[d], d)
        new_y = torch.where(breaks, self.ball_y, new_y)

        bottom = ~ceiling & ~hits_brick & (new_y == SIZE - 1)
        # A cleared wall comes back as the ball reaches the bottom row.
        cleared = bottom & ~self.bricks.view(-1, SIZE * SIZE)[:, SIZE:4 * SIZE].any(-1)  # bricks only stand in rows 1-3
        if cleared.any():
            self.bricks[cleared, 1:4] = True
        under_old = bottom & (self.ball_x == self.paddle)
        under_new = bottom & ~under_old & (new_x == self.paddle)
        d = torch.where(under_old, flip_y[d], torch.where(under_new, flip_xy[d], d))
        new_y = torch.where(under_old | under_new, self.ball_y, new_y)
        lost = bottom & ~under_old & ~under_new

        self.strike = hits_brick  # as MinAtar: any brick contact (a break or not) holds the next one off
        self.last_x, self.last_y = self.ball_x, self.ball_y
        self.ball_x, self.ball_y, self.dir = new_x, new_y, d
        return breaks.float(), lost

    def _render(self) -> torch.Tensor:
        obs = self.grid()
        self.paint(obs, "paddle", torch.full_like(self.paddle, SIZE - 1), self.paddle)
        self.paint(obs, "trail", self.last_y, self.last_x)
        self.paint(obs, "ball", self.ball_y, self.ball_x)
        obs[:, self.channels.index("brick")] = self.bricks
        return obs
