param speed = 10 mm/s;
