frame belt {
    origin at tool
    orientation fixed to world
    constrain tool orientation fixed to world
    feedforward y 10 mm/s in world
    feedforward x 2 mm/s
}
