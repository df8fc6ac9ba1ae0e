"""OSSID: online self-supervised instance detection, on simulated streams."""

__version__ = "0.1.0"
