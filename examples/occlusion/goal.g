# occlusion example (examples/make_occlusion.py; planner seed 0)
behind(red_box, crate) and right(blue_box, red_box)
