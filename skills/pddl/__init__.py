"""Any PDDL problem as a world to explore, through unified-planning's simulator."""
