# let captures a measurement once; if decides once; else if chains
frame f { origin at tool  orientation fixed to tool }
task probe(depth = 5 mm) {
    let contact = y position
    if contact > depth and not x force > 2 N {
        move compliantly in f { x: velocity 0 mm/s  y: velocity -5 mm/s  az: velocity 0 rad/s } until y position < contact - 2 mm
    } else if contact > 1 mm {
        move compliantly in f { x: velocity 0 mm/s  y: force 5 N  az: velocity 0 rad/s } until time > 1 s
    } else {
    }
}
let start = y position
run probe
if start < 1 mm {
    run probe(depth = 2 mm)
}
