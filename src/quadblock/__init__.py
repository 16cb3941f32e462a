"""quadblock: automatic quadrilateral multiblock decomposition of 2D domains."""

__version__ = "0.1.0"
