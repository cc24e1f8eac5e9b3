"""Unit conversions for what is shown to people: intrudem computes and stores SI, and
converts only in figures, tables and sentences."""
MM = 1e3  # [mm/m]: a length [m] times MM is in mm
MN_M = 1e3  # [mN m / (N m)]: a torque per depth [N m/m] times MN_M is in mN m/m
DEG = 57.29577951308232  # [deg/rad]: 180 / pi
