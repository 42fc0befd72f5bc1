"""Human- and robot-centric costmaps (paper Section 2.1, eqs. 1-7): exact functions and grids.

- `exact`: distance (eqs. 1-2) and visibility (eq. 3, rescaled to [0, 1]) in closed form.
- `reach`: the human arm's GIK and comfort costs f1-f3 (eqs. 4-7) and the LWR's reachability.
- `grid`: regular 3-D grids in an agent frame, trilinear lookup, the on-disk cache.
- `maps`: the four grids with their parameters (`CostmapParams`, `load_costmaps`).
- `assess`: the SPARK assessment (`Assessment`) from the maps and the scene, pure.
"""
