param a = 1 mm + 2 N
param b = sin(3 mm)
param c = ramp(0 mm, 1 N, 2 s)
