# @package _global_
# PPO on Pendulum-v1 (the torch pendulum). rl-zoo's GAE lambda (0.95), no entropy bonus, ten epochs
# per batch; 32 torch copies and 4096 frames per batch (128 steps each) with minibatches of 512 keep a
# gradient step cheap (with 16 copies and minibatches of 256 the first solve came later on two seeds of
# 0-2: benchmarks/results/pendulum-ppo-2026-12-15.md).
# gamma 0.95 (a horizon of ~20 steps, where rl-zoo's 0.9 gives ~10), ReLU units and a gradient-norm clip
# of 10: the critic's regression gradients (norms ~100 early, ~2 late) set the norm that the clip scales
# the whole step by, so at the family's 0.5 every actor step was shrunk with them. The three together
# gave a better final policy than any one or two of them (benchmarks/results/finals-2026-12-17/: the
# figures and the commands).
# A squashed Gaussian (algo.distribution=auto) with a state-independent log std starting at 0.
# Evaluations are 8192 frames apart; the run records its first confirmed solve (time and frames) and
# trains on to its budget, as the learning rate anneals to 0: a policy stopped at its first confirmed
# solve can still score below the bar on fresh episodes.
total_frames: 300000
env:
  num_envs: 32
algo:
  frames_per_batch: 4096
  minibatch_size: 512
  epochs: 10
  lr: 0.001
  gamma: 0.95
  gae_lambda: 0.95
  entropy_coef: 0.0
  max_grad_norm: 10.0
network:
  hidden_sizes: [64, 64]
  activation: relu
eval:
  interval_frames: 8192
  stop_on_solve: false
