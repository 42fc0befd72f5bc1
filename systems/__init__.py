"""Drake LeafSystems: thin adapters from ports and context state to the pure functions of attn_drake."""
