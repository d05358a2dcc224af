"""The generator: the cell rendered through the Jinja templates into KRL, and written
atomically into the controller tree."""
