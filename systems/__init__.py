"""Drake LeafSystems: thin adapters from ports and context state to the pure core."""
