"""The two languages of neurosym: goals (``.g``) and domains (``.pddl``)."""
