# drawer example (examples/make_examples.py, seed 2)
on(blue_chips, cabinet)
left(blue_chips, mesh_049)
not inside(blue_chips, drawer_left)
