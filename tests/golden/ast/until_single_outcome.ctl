move compliantly in f { x: velocity 1 mm/s y: force 1 N az: velocity 0 rad/s } until distance > 100 mm for 0.5 s => done
