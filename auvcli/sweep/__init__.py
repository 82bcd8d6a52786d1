"""Speed sweeps: trim, linearisation, design and closed-loop simulation over a grid of
speeds, feasibility flags, and the gain-scheduled controller built from the sweep."""
