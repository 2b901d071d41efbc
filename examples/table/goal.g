# table example (examples/make_examples.py, seed 0)
inside(pink_can, bin)
