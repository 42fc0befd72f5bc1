"""Diagram builders: wire the systems into one Diagram from a scenario."""
