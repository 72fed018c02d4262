# The 4x3 gridworld (R&N ch. 17; CSE 478 deck value iteration): wall (2,2), terminals (4,3)=+1 and (4,2)=-1, start
# (1,1). Rewards R(s) on states ("state" convention: the episode steps into a terminal and exits
# from it with its reward). Observations: one-hot "observation" and the "state" index.
name: gridworld
num_envs: 64
max_episode_steps: 100  # truncation (never termination)
solved_return: null     # null: "solved" means the greedy policy is optimal in every state
living_reward: -0.04    # R(s) of the non-terminal cells (the deck's VI example uses 0)
noise: 0.2              # 0.8 intended, 0.1 to each perpendicular side
start: [1, 1]           # a cell, or "any" for exploring starts
