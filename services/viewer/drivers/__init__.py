"""The viewer's output: Foxglove channels on a foxglove.Context (a server or a file)."""
