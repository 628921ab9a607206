# MiniGrid DoorKey of any size >= 5: pick up the key, unlock the door, reach the goal.
name: doorkey
size: 8
layout_seed: 0       # fixes walls, door, key, start and goal
max_steps: null      # episode length; null = MiniGrid's default (10 * size^2)
random_start: false  # true: episodes start in a uniformly random reachable state
task: open_door      # open_door (the paper's success criterion) | reach_goal
id: null             # env=minigrid only
obs: compact         # compact (the published vector) | grid | egocentric | pixels (conf/env/minigrid.yaml)
tile_size: 4         # pixels per cell for obs=pixels
actions: directional # always directional here (env=minigrid has native actions)
interactions: null   # env=minigrid only
