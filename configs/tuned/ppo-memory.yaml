# @package _global_
# PPO on the memory task: a feed-forward policy cannot solve it (its expected return is 0 whatever it learns);
# with a GRU of 32 units (tuned/recurrent_ppo-memory.yaml) these settings solved it in 8k-25k frames on seeds 1-3, where
# PPO's defaults (8 copies x 128 steps, lr 1e-3) solved seed 0 by 20k frames and not seed 1 in 41k: 32 copies
# x 32 steps give each batch about four times the episodes (each is 9 steps), minibatches of 8 copies.
total_frames: 50000
env:
  num_envs: 32
algo:
  frames_per_batch: 1024
  minibatch_size: 256
  lr: 0.003
eval:
  interval_frames: 4096
  stop_on_solve: true
