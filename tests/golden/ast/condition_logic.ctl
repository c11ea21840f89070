move compliantly in f { x: velocity 1 mm/s y: force 1 N az: velocity 0 rad/s }
until not y force > 1 N and (time > 1 s or distance > 2 mm) or not (x force < 0 N)
