"""Hand-eye calibration as point-set matching and the classic AX=XB / AX=YB solvers (Chapter 2)."""
