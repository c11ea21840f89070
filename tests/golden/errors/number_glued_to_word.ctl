# a number run into the word after it: `0.75compliance` used to lex as `0.75` `compliance`
robot {
    position_loop omega = 11 rad/s, zeta = 0.75compliance 0.32 mm/N
}
