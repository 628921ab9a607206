# Directed, with no exact state key: the frontier explorer over cells of the newest level's
# learned Laplacian embedding f(s). A uniform random choice until the DAG has a level (level 1
# explores like explorer=random), and for the first decisions after each new level, whose
# embeddings set the cell widths. Memory starts afresh with each level's embedding.
name: latent
dims: 4          # the cell is made of eigenvectors 2..dims+1 of the newest level's encoder
cell: 0.25       # cell width, in standard deviations of each eigenvector over the calibration
calibrate: 500   # uniform decisions after each new level whose embeddings set those widths
