"""SDFormat/URDF models, resolvable as package://attn_drake/..."""
