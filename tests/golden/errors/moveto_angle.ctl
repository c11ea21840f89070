move to world (1 mm, 2 mm, 3 mm) at 20 mm/s
