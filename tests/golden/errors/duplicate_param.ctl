param speed = 10 mm/s
param speed = 20 mm/s
