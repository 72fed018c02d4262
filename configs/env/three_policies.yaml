# The three-policy MDP of Bryan Pardo's "Reinforcement Learning" deck ("Policies", "Comparing Policies"):
# 0 -> 1 or 2 -> 3 or 4 -> 5 (terminal); its three policies score 3, 12 and -988.
# Transition rewards R(s, a, s'); every episode is three steps.
name: three_policies
num_envs: 64
max_episode_steps: 10
solved_return: null
