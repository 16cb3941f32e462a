"""quadblock: automatic quadrilateral multiblock decomposition of 2D domains."""
