# @package _global_
# PPO on MinAtar Breakout with the policy-gradient family's pixel-game default, the MLP ([256, 256],
# relu; deeprl.config.default_network): 64 copies x 64 steps per batch (4096 frames), 4 epochs of 4
# minibatches of 1024, lr 1e-3 annealed, 4M frames. network=minatar_cnn sat near 6 for a million
# frames or more on seed 0, with 4 or 8 epochs (README, "Pixel games: Breakout").
total_frames: 4000000
env:
  num_envs: 64
algo:
  frames_per_batch: 4096
  minibatch_size: 1024
  lr: 0.001
eval:
  interval_frames: 250000
checkpoint:
  interval_frames: 250000
