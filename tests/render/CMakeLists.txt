# The renderer (issue 3) is not in this commit yet.
