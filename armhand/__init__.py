"""armhand: precision (fingertip) grasping with integrated arm-hand systems.

This top-level package holds what every other package shares (errors, input checks, frames, the
command line and the benchmark runner) and, in later modules, the arm-hand IK of Chapter 4.
Importing it is cheap: nothing here imports Pinocchio or meshcat at import time.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
