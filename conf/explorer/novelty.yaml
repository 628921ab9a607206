# Count-based: a node never run from this state, else the node whose observed outcome state
# was reached least often while exploring (ties at random). Memory is kept across levels.
name: novelty
memory: exploration   # what counts as run: exploration | run (skill learning's decisions too)
