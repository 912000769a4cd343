"""The routing loop (`loop.py`), the actions that record on the route (`actions.py`) and
the recoveries (`recover.py`): the only writer of a `Route`."""

from services.routing_supervisor.procedure.loop import Procedure

__all__ = ["Procedure"]
