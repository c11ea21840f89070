world insertion { tilt = 2 mm, offset = 1 deg, depht = 40 mm, peg_width = 0 mm }
