frame f {
    origin at tool

robot { rate 50 Hz }
