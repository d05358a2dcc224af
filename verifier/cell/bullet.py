"""PyBullet, imported and connected in one place.

`BulletClient` is one physics server (DIRECT, or GUI for `krlgen verify --gui`) whose methods
are PyBullet's functions with this server's `physicsClientId` bound, the way bullet3's own
`pybullet_utils.bullet_client` does it, so no call in the cell passes the id by hand. The bound
functions are made once per client, not looked up per call: the cell calls them every 1 ms step.
Importing PyBullet prints its build time on stderr; that line is kept out of krlgen's output.
"""

from __future__ import annotations

import functools
import os
import sys
from typing import ClassVar

import numpy as np


def _import_quietly():
    """PyBullet's module, imported with its build-time banner (printed by its C code on file
    descriptor 2) sent to /dev/null; an error while importing still reaches stderr."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
            import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return pybullet


pb = _import_quietly()

# PyBullet's functions that need no physics server: pure maths on poses and quaternions.
_NO_SERVER = {
    "getQuaternionFromEuler",
    "getEulerFromQuaternion",
    "getMatrixFromQuaternion",
    "getQuaternionFromAxisAngle",
    "getAxisAngleFromQuaternion",
    "getDifferenceQuaternion",
    "getQuaternionSlerp",
    "multiplyTransforms",
    "invertTransform",
    "rotateVector",
    "calculateVelocityQuaternion",
    "computeViewMatrix",
    "computeViewMatrixFromYawPitchRoll",
    "computeProjectionMatrix",
    "computeProjectionMatrixFOV",
    "connect",
    "disconnect",
    "isConnected",
}


class BulletClient:
    """One PyBullet physics server; `client.loadURDF(...)` is `pb.loadURDF(...,
    physicsClientId=client.id)`, and likewise for every function that talks to a server.

    A DIRECT server that is disconnected is emptied (`resetSimulation`) and kept for the next
    client of the process instead of being shut down: connecting costs about 5 ms, a trial's
    whole physics about 200 ms, and a sweep's worker builds one cell per trial. An emptied
    server holds no body, constraint or saved state; every setting the cell relies on (gravity,
    the solver's parameters) the cell sets again when it builds. A process forked from one that
    kept a server (a sweep's worker) does not use the copy: it connects its own."""

    # The emptied DIRECT server kept, at most one, with the process that kept it: (pid, id).
    _idle: ClassVar[list[tuple[int, int]]] = []

    def __init__(self, gui: bool = False):
        self.gui = gui
        kept = BulletClient._idle
        if kept and kept[0][0] != os.getpid():
            kept.clear()  # the parent's, copied by fork: not this process's to use
        if not gui and kept:
            self.id = kept.pop()[1]
        else:
            self.id = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self.id < 0:
            raise RuntimeError("PyBullet could not connect (a GUI may be open already)")
        for name in dir(pb):
            function = getattr(pb, name)
            if callable(function) and not name.startswith("_") and name not in _NO_SERVER:
                setattr(self, name, functools.partial(function, physicsClientId=self.id))

    @property
    def connected(self) -> bool:
        return self.id is not None and bool(pb.isConnected(self.id))

    def disconnect(self) -> None:
        """End this client (again: nothing): a GUI's server is shut down, a DIRECT one emptied
        and kept for the next client, where none is kept yet."""
        if self.connected:
            if not self.gui and not BulletClient._idle:
                pb.resetSimulation(physicsClientId=self.id)
                BulletClient._idle.append((os.getpid(), self.id))
            else:
                pb.disconnect(self.id)
        self.id = None


def placeholder_visual(client: BulletClient) -> int:
    """A visual shape for the links of a cell that nothing renders (a point-sized box). A link
    given none (-1) is drawn from its collision shapes, which PyBullet's renderer tessellates
    into hulls when the body is created, capsules and cylinders included: 5 ms for the cable's
    20 links, a third of building a cell, that only a rendered view needs."""
    return client.createVisualShape(pb.GEOM_BOX, halfExtents=[1e-4] * 3)


def bounds_corners(client: BulletClient, body: int, link: int) -> np.ndarray:
    """The eight corners (m, world) of the box in which the broadphase holds a link's shapes."""
    low, high = client.getAABB(body, link)
    return np.array([[(low, high)[b >> k & 1][k] for k in range(3)] for b in range(8)])


def quaternion_from_matrix(r: np.ndarray) -> tuple[float, float, float, float]:
    """PyBullet's quaternion (x, y, z, w) of a rotation matrix, through KUKA's A, B, C (the one
    conversion, krlgen.model.frames.abc_from_matrix) and PyBullet's own Euler convention
    (roll about x = C, pitch about y = B, yaw about z = A: the same Z-Y'-X'' turn)."""
    import math

    from krlgen.model.frames import abc_from_matrix

    a, b, c = abc_from_matrix(tuple(tuple(float(v) for v in row) for row in r))
    return pb.getQuaternionFromEuler([math.radians(c), math.radians(b), math.radians(a)])


def matrix_from_quaternion(q) -> np.ndarray:
    """The 3x3 rotation matrix of PyBullet's quaternion (x, y, z, w)."""
    return np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)
