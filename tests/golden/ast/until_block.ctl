move compliantly in f { x: velocity 1 mm/s y: force 1 N az: velocity 0 rad/s } until {
    y position > 3 mm => next
    az displacement >= 0.2 rad => done
    x velocity <= -1 mm/s for 1 s => fail "backwards"
    time > 10 s => fail
}
