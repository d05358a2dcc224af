"""The cell-file model, the bottom layer: the cell (loaded and validated), units, frames,
the robot's data, KRL names and literals, and how findings are reported."""
