# rgbd example (examples/rgbd/make_example.py, seed 0)
on(pink_can, low_table)
