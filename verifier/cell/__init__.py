"""The cell a program runs in: the physical cell (PyBullet: arm, gripper, cable, barriers)
and the ideal cell of `krlgen run --cell`."""
