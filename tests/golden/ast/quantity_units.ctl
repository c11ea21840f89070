param a = 8.3 /s
param b = 71 %
param c = 0.0001 rad/(N*mm)
param d = 1e-3 m
param e = .5 mm
param f = 3 deg
param g = 2 kN
param h = 20 ms
