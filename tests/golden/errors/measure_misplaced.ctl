frame f { origin at tool  orientation fixed to tool }
move compliantly in f { x: velocity y force * 1 mm/(s*N) y: force 10 N az: velocity 0 rad/s } until time > 1 s
