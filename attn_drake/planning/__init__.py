"""Human-aware motion planning, Drake-free: T-RRT on costmaps, smoothing, timing (Section 2.3)."""
