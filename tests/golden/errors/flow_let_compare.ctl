frame f { origin at tool  orientation fixed to tool }
let p = y position
if p < 2 N { move compliantly in f { x: velocity 0 mm/s  y: velocity 0 mm/s  az: velocity 0 rad/s } until time > 1 s }
