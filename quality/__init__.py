"""Grasp quality: grasp matrices, force closure and the Ferrari-Canny Q (Chapter 3)."""
