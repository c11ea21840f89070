frame w { origin at world (10 N, 5) orientation fixed to world 3 mm  feedforward y 2 N  feedforward q 1 mm/s }
