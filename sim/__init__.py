"""ossid-sim simulator: cluttered tabletop RGB-D streams with exact ground truth, as BOP datasets."""

__version__ = "0.1.0"
