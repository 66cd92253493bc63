"""What is read and written: versioned JSON, atoms, PDDL domains and problems, plans."""
