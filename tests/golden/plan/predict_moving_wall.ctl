# a receding wall (eq. 16, 17): 20 mm/s gives a force error v0/K_vx; the I law loses contact
world wall { velocity = 20 mm/s }
robot { compliance 0.32 mm/N }
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x: velocity 0 mm/s
    y: force 10 N using PI
    az: velocity 0 rad/s
} until time > 5 s => done
move compliantly in f {
    x: velocity 0 mm/s
    y: force 10 N using I
    az: velocity 0 rad/s
} until time > 5 s => done
