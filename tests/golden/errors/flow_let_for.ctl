frame f { origin at tool  orientation fixed to tool }
let p = y position
move compliantly in f { x: velocity 0 mm/s  y: velocity 0 mm/s  az: velocity 0 rad/s } until time > 1 s for p
