move compliantly in f {
    x: velocity 10 mm/s
    y: velocity -2 mm/s
    az: velocity 0.1 rad/s
} until time > 1 s
