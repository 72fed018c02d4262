# @package _global_
# PPO on MinAtar Breakout with the policy-gradient family's pixel-game default, the MLP ([256, 256],
# relu; deeprl.config.default_network): 64 copies x 64 steps per batch (4096 frames), 8 epochs of 4
# minibatches of 1024, lr 1e-3 annealed, 3M frames (README, "Pixel games: Breakout"). The 8 epochs
# matter: with 4, seed 2 sat near 7 for 2M frames (its policy's entropy fell to 0.25 by 250k frames);
# with 8 it passed 10 by 250k. network=minatar_cnn sat near 6 on seed 0 for a million frames or more.
total_frames: 3000000
env:
  num_envs: 64
algo:
  frames_per_batch: 4096
  minibatch_size: 1024
  epochs: 8
  lr: 0.001
eval:
  interval_frames: 250000
checkpoint:
  interval_frames: 250000
