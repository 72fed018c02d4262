# @package _global_
# SAC on Gymnasium's LunarLanderContinuous-v3 (the table ran v2) with rl-zoo's hyperparameters
# (DLR-RM/rl-baselines3-zoo, hyperparams/sac.yml, LunarLanderContinuous-v3), in deeprl's units: one
# gradient step of 256 per frame, every step size from 7.3e-4 linearly to 0 over the budget (rl-zoo's
# lin_7.3e-4, the temperature's with them), the temperature tuned from 1 toward -dim(A) (ent_coef auto),
# tau 0.01, 10k random steps first, a buffer of 1M, two ReLU layers of 400 and 300 for the actor and
# the critics. 4 copies x 16 frames per batch with 64 gradient steps keep the ratio.
total_frames: 499968  # 7,812 whole batches: within rl-zoo's 500k (the collector rounds a budget up to whole batches)
env:
  num_envs: 4
algo:
  frames_per_batch: 64
  updates_per_batch: 64
  batch_size: 256
  buffer_size: 1000000
  warmup_frames: 10000
  lr: 0.00073
  alpha_lr: 0.00073
  lr_end: 0.0
  alpha_init: 1.0
  gamma: 0.99
  tau: 0.01
network:
  hidden_sizes: [400, 300]
eval:
  interval_frames: 10000
