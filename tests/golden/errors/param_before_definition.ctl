param a = 2 * b
param b = 1 mm
