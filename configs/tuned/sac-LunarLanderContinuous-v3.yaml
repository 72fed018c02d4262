# @package _global_
# SAC on Gymnasium's LunarLanderContinuous-v3 (the table ran v2) with rl-zoo's hyperparameters
# (DLR-RM/rl-baselines3-zoo, hyperparams/sac.yml, LunarLanderContinuous-v3), in deeprl's units: one
# gradient step of 256 per frame, every step size from 7.3e-4 linearly to 0 over the budget (rl-zoo's
# lin_7.3e-4, the temperature's with them), the temperature tuned from 1 toward -dim(A) (ent_coef auto),
# tau 0.01, 10k random steps first, a buffer of 1M, two ReLU layers of 400 and 300 for the actor and
# the critics. 4 copies x 16 frames per batch with 64 gradient steps keep the ratio. Two differences,
# chosen on seed 0 for this machine's time: two layers of 256 in place of 400 and 300 (a gradient step
# ~9 ms on one core here in place of ~14), and 200k frames in place of 500k (seed 0 evaluated at 258.6
# after 100k frames). Half the gradient steps per frame (32 a batch, 300k frames) did worse on seed 0:
# it hovered between -50 and 25 for 180k frames.
total_frames: 199936  # 3,124 whole batches (the collector rounds a budget up to whole batches)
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
  hidden_sizes: [256, 256]
eval:
  interval_frames: 10000
