frame f { origin at tool  orientation fixed to tool }
move compliantly in f { x: velocity 0 mm/s y: force 10 N az: velocity 0 rad/s } until time < 0 s
move compliantly in f { x: velocity 0 mm/s y: force 10 N az: velocity 0 rad/s } until {
    distance < 0 mm => done
    time > 5 s => next
}
