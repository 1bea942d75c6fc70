"""dem/particles."""
