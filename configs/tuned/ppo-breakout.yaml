# @package _global_
# PPO on MinAtar Breakout with MinAtar's CNN: 64 copies x 64 steps per batch (4096 frames), 8 epochs
# of 4 minibatches of 1024, lr 1e-3 annealed, 2M frames. The CNN needs the 8 epochs: with 4 it
# stayed near 6 for the first million frames (README, "Pixel games: Breakout").
total_frames: 2000000
env:
  num_envs: 64
algo:
  frames_per_batch: 4096
  minibatch_size: 1024
  epochs: 8
  lr: 0.001
eval:
  interval_frames: 100000
checkpoint:
  interval_frames: 250000
