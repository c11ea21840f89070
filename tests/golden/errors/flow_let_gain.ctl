frame f { origin at tool  orientation fixed to tool }
let p = y position
move compliantly in f { x: velocity 0 mm/s  y: force 10 N using PI(ki = p)  az: velocity 0 rad/s } until time > 1 s
