param press = 50 %
