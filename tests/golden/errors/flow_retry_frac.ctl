frame f { origin at tool  orientation fixed to tool }
retry 2.5 times { move compliantly in f { x: velocity 0 mm/s  y: velocity 0 mm/s  az: velocity 0 rad/s } until time > 1 s }
