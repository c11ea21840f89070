robot {
    rate 50 Hz
    rate 100 Hz
    compliance { x: 0.3 mm/N  x: 0.2 mm/N }
}
frame f { origin at tool  origin at world (0 mm, 0 mm) }
task t(a, a) {}
world wall { friction = 0.1, friction = 0.2 }
