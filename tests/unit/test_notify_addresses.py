"""Two launchers in one process (a suite's cells side by side) get apart notify addresses."""

from __future__ import annotations

from shared.deployment.notify_listener import NotifyAddresses


def test_two_launchers_never_share_an_abstract_address() -> None:
    a, b = NotifyAddresses(use_files=False), NotifyAddresses(use_files=False)
    assert a.address("sim_cell-1") != b.address("sim_cell-1")
    assert a.address("sim_cell-1").startswith("@cableroute-")
    assert a.address("sim_cell-1") != a.address("sim_cell-2")
