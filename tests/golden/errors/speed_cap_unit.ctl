frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force 20 N using PI limit 30 N
    az: velocity 0 rad/s
} until time > 1 s
