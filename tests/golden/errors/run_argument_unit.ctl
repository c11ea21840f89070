task follow(v = 10 mm/s) {}
run follow(v = 5 N)
run follow(5)
