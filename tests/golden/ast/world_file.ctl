world "worlds/my_plate.toml" { friction = 0.2 }
