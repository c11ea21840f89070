frame peg { origin at tool  orientation fixed to tool }
move compliantly in peg { x: force 0 N y: force 10 N az: track on velocity } until time > 1 s
move compliantly in peg { x: track on force y: velocity 1 mm/s az: velocity 0 rad/s } until time > 1 s
