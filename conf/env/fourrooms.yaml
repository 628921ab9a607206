# MiniGrid FourRooms (19x19, 260 free cells), fixed start and goal per layout seed.
name: fourrooms
size: 19
layout_seed: 0       # fixes walls, start and goal
max_steps: 100       # episode length in primitive steps
random_start: false  # true: episodes start in a uniformly random reachable state
task: reach_goal
id: null             # env=minigrid only
obs: compact         # compact (the published vector) | grid | pixels (see conf/env/minigrid.yaml)
tile_size: 4         # pixels per cell for obs=pixels
actions: directional # always directional here (env=minigrid has native actions)
interactions: null   # env=minigrid only
