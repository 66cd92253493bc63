"""Plans carried out: replay through the model or a world, and following an instruction."""
