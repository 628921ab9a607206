# Any registered MiniGrid world (all MiniGrid-* ids of minigrid 3.x but Dynamic-Obstacles), run
# as one fixed MDP: env.id picks it, env.layout_seed freezes its layout (or draws one per episode).
name: minigrid
id: null             # e.g. MiniGrid-KeyCorridorS3R3-v0 (required)
size: null           # the id fixes the size
layout_seed: 0       # the seed MiniGrid generates the layout from; every reset restores it | episode: a new layout every episode
layout_range: [0, 1000]  # with layout_seed=episode: the seeds [first, end) its layouts are drawn from
max_steps: null      # episode length; null = the env's own max_steps
random_start: false  # true: start in a uniformly random reachable state (needs the graph within quality.max_states)
task: reward         # reward (the env's own positive reward) | open_door | reach_goal | pickup:<object> (pickup:key, pickup:blue_ball)
obs: compact         # compact (vector) | grid (symbolic, full) | egocentric (7x7 view, not Markov) | pixels (top-down RGB)
tile_size: 4         # pixels per cell for obs=pixels
actions: directional # directional (face and move right/down/left/up) | native (turn left/right, forward)
interactions: null   # null: the interactions the layout can use (pickup, drop, toggle; done where the env reads it) | a list
