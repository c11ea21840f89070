move compliantly in f {
    x: force 0 N using I
    y: velocity 5 mm/s
    az: track on force using I(ki = 1 /s)
} until time > 1 s
