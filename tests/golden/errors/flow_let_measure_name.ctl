frame f { origin at tool  orientation fixed to tool }
let time = y position
