# @package _global_
# The decks' DQN (Module 4: Reinforcement Learning; CSE 478 Robot Autonomy): the TD target
# r + gamma max_a' Q_target(s', a') from a frozen copy of Q, copied every target_update_interval
# gradient steps, regressed with the squared error, and no Double DQN. Everything else is the
# default for the env (configs/tuned/dqn-<env>.yaml where there is one).
#   python -m deeprl.train algo=dqn +deck=dqn
algo:
  target_update: hard
  loss: l2
  double_dqn: false
