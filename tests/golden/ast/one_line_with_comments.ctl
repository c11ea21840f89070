# a whole program on one line, with comments
frame f { origin at tool orientation fixed to tool } task t { move compliantly in f { x: velocity 1 mm/s y: force 1 N az: velocity 0 rad/s } until time > 1 s } run t  # and the run
