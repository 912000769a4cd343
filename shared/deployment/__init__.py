"""Deployment: bringing a cell up and keeping it up — graph files and their schema, the
launcher, the Zenoh router's process, access list, credentials and TLS, systemd units.

Only the CLI (`services.commands`), the router service and the recorder (which records the
graph file) use it; no service's behaviour depends on how it was deployed
(tests/unit/test_layers.py).
"""
