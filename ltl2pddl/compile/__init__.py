"""Instructions compiled into the domain: the product with the automaton, UP's PDDL3 route."""
