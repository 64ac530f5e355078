"""marcopolo: a Python client of the marcopolo.v1 gRPC service.

Build a `World` (or load one with `World.from_snapshot` /
`World.from_scenario`), send it with a `Client` to `marcopolo serve` (by
default the process's own, started on loopback on first use, or one of
your own: `local_server()`; or `Client("HOST:PORT")`), and
read the fields as NumPy arrays (`fields.gain[j, iy, ix]`, cell centres
`fields.x[ix]`, `fields.y[iy]`) and paths as (n, 2) arrays. The proto,
proto/marcopolo/v1/marcopolo.proto, is the reference for units and
defaults; its generated modules are `marcopolo.v1.marcopolo_pb2{,_grpc}`.
`Client.create_game` holds a game on the server (`Game.step`, `render`);
`marcopolo.env` makes PettingZoo and Gymnasium environments of it.
"""

# First: grpcio's fork support is read when grpc is imported (see _fork.py).
from . import _fork  # noqa: F401, I001
from .binary import find_binary
from .client import Client
from .errors import BinaryError, NoServerError, ServiceError
from .game import Action, Direction, Game
from .local import LocalServer, local_server
from .replies import Association, Candidate, Deployment, Fields, PathPlan, Task
from .world import Detection, Sensor, Track, World

__all__ = [
    "Action",
    "Association",
    "BinaryError",
    "Candidate",
    "Client",
    "Deployment",
    "Detection",
    "Direction",
    "Fields",
    "Game",
    "LocalServer",
    "NoServerError",
    "PathPlan",
    "Sensor",
    "ServiceError",
    "Task",
    "Track",
    "World",
    "find_binary",
    "local_server",
]
