# a planar robot's compliance acts at the tool tip: no centre, no arm
world wall
robot {
    arm point
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  az: 0.0001 rad/(N*mm)  centre at (0 mm, 0 mm, -60 mm) }
}
