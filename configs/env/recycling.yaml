# The recycling robot (INFOB2KI deck; Sutton & Barto ex. 3.3): battery high/low; search, wait, recharge.
# Continuing (no terminal state): episodes are cut by the time limit. Transition rewards.
name: recycling
num_envs: 64
max_episode_steps: 100
solved_return: null
alpha: 0.8              # P(high stays high | search)
beta: 0.4               # P(low stays low | search)
r_search: 2.0
r_wait: 1.0
r_rescue: -3.0          # battery ran out while searching
