move compliantly in f {
    x: velocity 1 mm/s
    y: force 1 N
    az: velocity 0 rad/s
    feedforward y 3 mm/s in world
    constrain frame orientation fixed to world
} until time > 1 s
