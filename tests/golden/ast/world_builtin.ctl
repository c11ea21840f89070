world contour
