# I force laws: designed (ki = 0.5 wp, eq. 9), scaled, and as written
world wall
robot { compliance 0.25 mm/N }
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x: force 0 N using I
    y: force 12 N using I(speed = 50 %)
    az: force 0 N*mm using I(ki = 3 /s)
} until y force > 10 N for 0.1 s
