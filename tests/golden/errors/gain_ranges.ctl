frame f { origin at tool  orientation fixed to tool }
move compliantly in f { x: velocity 0 mm/s y: force 10 N using PI(kp = -1, ki = 0 /s) az: velocity 0 rad/s } until time > 1 s
