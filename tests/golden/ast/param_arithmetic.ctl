param a = 2 mm
param b = -(a + 3 mm) * 2 / (4 - 1)
param c = a - (b - 1 mm)
