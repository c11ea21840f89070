task t {
    move compliantly in f { x: velocity 1 mm/s y: force 1 N az: velocity 0 rad/s }
