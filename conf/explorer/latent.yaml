# Directed, with no exact state key: the frontier explorer over cells of the newest level's
# learned Laplacian embedding f(s); before the DAG has a level (level 1), of an untrained
# encoder's random smooth features. The first decisions with each new embedding are uniform and
# set the cell widths. Memory starts afresh with each level's embedding.
name: latent
dims: 4            # the cell is made of eigenvectors 2..dims+1 of the newest level's encoder
cell: 0.25         # cell width, in standard deviations of each eigenvector over the calibration
first_cell: 0.0625 # the same for the untrained encoder's features at level 1
calibrate: 500     # uniform decisions with each new embedding, whose embeddings set the widths
