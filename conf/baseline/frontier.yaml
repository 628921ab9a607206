# Discovery's frontier explorer over the primitives for the whole budget, learning nothing: what
# the exploration alone finds, without the Laplacian or skills (the control for both).
name: frontier
