"""Scenarios, the command-line interface, experiment and benchmark runners."""
