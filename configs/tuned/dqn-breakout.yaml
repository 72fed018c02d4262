# @package _global_
# DQN on MinAtar Breakout with MinAtar's CNN: 8 copies, 32 frames per round of 8 gradient steps (one
# step per 4 frames, batches of 64), lr 5e-4, 3-step returns, 5k random warm-up frames, epsilon
# 1 -> 0.05 over 100k frames, 500k frames (benchmarks/results/minatar-2026-12-14.md, with the figures). The
# 3-step returns carry a brick's reward back to the paddle's move that sent the ball, several steps
# earlier, which 1-step targets learn much more slowly.
total_frames: 500000
env:
  num_envs: 8
algo:
  frames_per_batch: 32
  updates_per_batch: 8
  batch_size: 64
  lr: 0.0005
  n_steps: 3
  warmup_frames: 5000
  eps_anneal_frames: 100000
eval:
  interval_frames: 50000
checkpoint:
  interval_frames: 100000
