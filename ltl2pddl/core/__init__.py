"""The symbolic values every stage shares: atoms, states, rules, the learned model, worlds."""
