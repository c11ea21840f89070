frame c { origin at tool  orientation tracked }
move compliantly in c { x: velocity 10 mm/s y: force 10 N az: track on velocity using state_feedback } until time > 1 s
