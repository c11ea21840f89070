move to tool (1 mm, 2 mm)
