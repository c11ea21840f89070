robot { rate 50 Hz/ }
