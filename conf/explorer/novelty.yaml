# Count-based: a node never run from this state, else the node whose observed outcome state
# was reached least often (ties at random). Memory is kept across levels.
name: novelty
