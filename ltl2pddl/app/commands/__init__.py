"""One module per command, each holding its parser and its handler; ``cli`` assembles them."""
