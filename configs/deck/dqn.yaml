# @package _global_
# The decks' DQN (Module 4: Reinforcement Learning; CSE 478 Robot Autonomy): the TD target
# r + gamma max_a' Q_target(s', a') from a frozen copy of Q, copied every target_update_interval
# gradient steps, regressed with the squared error, and no Double DQN. Everything else is the
# default for the env (configs/tuned/dqn-<env>.yaml where there is one).
#   python -m deeprl.train algo=dqn +deck=dqn
algo:
  target_update: hard
  # a copy every 100 gradient steps: on CartPole's default (8 steps per 128 frames) every 1,600 frames
  target_update_interval: 100
  loss: l2
  double_dqn: false
