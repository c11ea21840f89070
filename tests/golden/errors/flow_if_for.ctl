frame f { origin at tool  orientation fixed to tool }
if y force > 2 N for 1 s { move compliantly in f { x: velocity 0 mm/s  y: velocity 0 mm/s  az: velocity 0 rad/s } until time > 1 s }
