"""The KR C controller model: values and storage, the interpreter (advance run), interrupts,
the controller's ticks, motion (main run) and the KR 15's kinematics."""
