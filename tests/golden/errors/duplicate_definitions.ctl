frame f { origin at tool }
frame f { origin at tool }
task t {}
task t(a) {}
world wall
world contour
robot { rate 50 Hz }
robot { rate 10 Hz }
