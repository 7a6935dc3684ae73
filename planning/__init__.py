"""Grasp planning integrated with arm-hand IK (Chapter 5).

Not implemented yet: this package is reserved for the Chapter 5 planner (its own issue). It
installs with the distribution so that the layout is fixed from the start.
"""

__all__: list[str] = []
