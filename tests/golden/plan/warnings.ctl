# warnings: approach above the velocity limit, force above the force limit, tracking with no motion,
# a nearly unstable law
world wall
robot { compliance 0.32 mm/N  limit force 30 N  limit velocity 50 mm/s }
frame f { origin at tool  orientation tracked }
move compliantly in f {
    x: velocity 0 mm/s
    y: force 40 N
    az: track on velocity
} until y force > 35 N => done
move compliantly in f {
    x: velocity 0 mm/s
    y: force 5 N using I(ki = 13 /s)
    az: velocity 0 rad/s
} until time > 1 s => done
