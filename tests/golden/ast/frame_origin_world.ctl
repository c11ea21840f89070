frame fixed {
    origin at world (10 mm, -5 mm)
    orientation fixed to world 30 deg
}
