task follow(v, f = 10 N) {}
run follow(g = 1 mm/s)
run follow(v = 1 mm/s, 2 N)
run follow(1 mm/s, f = 2 N, f = 3 N)
run follow(1 mm/s, 2 N, 3 N)
