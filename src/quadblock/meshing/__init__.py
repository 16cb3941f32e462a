"""From a block layout to a quad mesh: intervals, transfinite blocks, smoothing (paper §7)."""
