"""Human- and robot-centric costmaps (paper Section 2.1, eqs. 1-7): exact functions and grids."""
