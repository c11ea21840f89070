frame f { origin at tool  orientation fixed to tool }
move compliantly in f { x: velocity 1 mm/s w: force 1 N az: velocity 0 rad/s } until time > 1 s
