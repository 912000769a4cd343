"""The viewer service: the cell live in Foxglove, over foxglove-sdk's WebSocket server."""
