frame f { origin at tool  orientation fixed to tool }
move compliantly in f { x: velocity maxi(1 mm/s, 2 mm/s) y: force abs(1 N, 2 N) az: velocity 0 rad/s } until time > 1 s
