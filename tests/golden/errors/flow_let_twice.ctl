frame f { origin at tool  orientation fixed to tool }
let p = y position
let p = x position
