run follow
run follow(20 mm/s)
run follow(v = 20 mm/s, f = 5 N)
run follow(20 mm/s, f = 5 N)
