# @package _global_
# The decks' REINFORCE (CSE 478 Robot Autonomy: policy gradient): ascend Sum_t grad log pi(a_t|s_t) G_t,
# the reward-to-go itself, with no baseline and no standardisation of G_t. Everything else is the
# default for the env (configs/tuned/reinforce-<env>.yaml where there is one).
#   python -m deeprl.train algo=reinforce +deck=reinforce
algo:
  baseline: false
  normalize_advantage: false
