# @package hydra.sweeper
# DQN on CartPole: python -m deeprl.tune algo=dqn env=cartpole tune.objective=solve_seconds
# Hydra's Optuna-sweeper syntax (deeprl/tune.py says why deeprl.tune reads it instead of the plugin).
params:
  algo.lr: tag(log, interval(5e-4, 1e-2))
  algo.batch_size: choice(64, 128, 256, 512)
  algo.updates_per_batch: range(4, 33, 4)
  algo.eps_anneal_frames: tag(int, interval(2000, 20000))
  algo.gamma: choice(0.98, 0.99)
