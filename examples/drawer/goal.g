# drawer example (examples/make_examples.py, seed 2)
inside(blue_chips, drawer_left)
