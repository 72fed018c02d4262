# @package _global_
# Recurrent PPO on the memory task: PPO's settings there (tuned/ppo-memory.yaml, where a feed-forward policy
# cannot do better than chance) with a GRU of 32 units, which solved it in 8k-25k frames on seeds 1-3.
defaults:
  - ppo-memory
  - _self_
algo:
  recurrent: gru
  recurrent_size: 32
