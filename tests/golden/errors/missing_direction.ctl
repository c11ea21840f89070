frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x: velocity 1 mm/s
    y: force 1 N
} until time > 1 s
