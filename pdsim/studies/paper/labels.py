"""The names the report, its claims and its figures give the paper's four confinements."""

LABELS = {"1d": "1D", "q1d": "quasi-1D", "q2d": "quasi-2D", "3d": "3D"}
