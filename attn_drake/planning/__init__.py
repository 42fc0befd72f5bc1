"""Human-aware motion planning, Drake-free: T-RRT on costmaps, smoothing, timing (paper Section 2.3)."""
