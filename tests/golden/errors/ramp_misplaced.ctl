frame f { origin at tool  orientation fixed to tool }
param p = ramp(0 N, 1 N, 1 s)
move compliantly in f { x: velocity 0 mm/s y: force 10 N az: velocity 0 rad/s } until y force > ramp(0 N, 5 N, 2 s)
