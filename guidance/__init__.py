"""Guidance library: path manager, sliding-mode and baseline guidance laws, design tools.

Pure Python and numpy; knows nothing of JSBSim. Every signal that leaves this package is a
frozen dataclass from :mod:`guidance.messages`.
"""
