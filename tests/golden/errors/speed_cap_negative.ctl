frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force 20 N limit -5 mm/s
    az: velocity 0 rad/s
} until time > 1 s
