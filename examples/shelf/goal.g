# shelf example (examples/make_examples.py, seed 0)
on(cyan_chips, shelf_bottom)
