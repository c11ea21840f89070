frame contact { origin at tool  orientation tracked }
move compliantly in contcat { x: velocity 1 mm/s y: force 1 N az: velocity 0 rad/s } until time > 1 s
