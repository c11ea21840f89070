frame f { origin at tool  orientation fixed to tool }
move compliantly in f { x: velocity 0 mm/s y: forse 1 N az: velocity 0 rad/s }
