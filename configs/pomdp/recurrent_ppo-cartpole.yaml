# @package _global_
# Recurrent PPO with a GRU on CartPole without velocities (rl-zoo's CartPoleNoVel-v1): the policy observes
# [x, theta] alone and must remember how they moved.
#   python -m deeprl.train algo=recurrent_ppo env=cartpole +pomdp=recurrent_ppo-cartpole
# rl-zoo's ppo_lstm.yml settings for the task (GAE(0.8), gamma 0.98, 20 epochs, no entropy bonus, lr and clip
# annealed), with a GRU of 64 units per role and 32 copies x 32 steps per batch, one minibatch of all 32 copies.
# Chosen on seeds 0 and 10 for time-to-solve (benchmarks/results/recurrent-2026-12-18/notes.md: the candidates,
# their figures and the command). The rest is tuned/ppo-cartpole.yaml's, which tuned/recurrent_ppo-cartpole.yaml
# applies first: the [64, 64] tanh network after the GRU, an evaluation every 8192 frames, stop on the first
# confirmed solve.
total_frames: 200000
env:
  velocities: false
  num_envs: 32
algo:
  recurrent: gru
  recurrent_size: 64
  init: orthogonal
  frames_per_batch: 1024
  minibatch_size: 1024
  epochs: 20
  gae_lambda: 0.8
  gamma: 0.98
  entropy_coef: 0.0
  lr: 0.002
  anneal_clip: true
