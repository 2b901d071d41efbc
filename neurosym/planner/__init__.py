"""Planning in a predicted state space: successors, search, plans and trees."""
