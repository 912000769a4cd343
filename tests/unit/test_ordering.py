"""NewerOnly: in-order source times pass, late and repeated ones do not, a restart does."""

from shared.ordering import NewerOnly


def test_in_order_late_duplicate_and_restart() -> None:
    order = NewerOnly(restart_s=1.0)
    taken = [
        t for t in (0.0, 0.004, 0.004, 0.012, 0.008, 0.016, 5.0, 0.1, 0.104) if order.accept(t)
    ]
    assert taken == [0.0, 0.004, 0.012, 0.016, 5.0, 0.1, 0.104]
    assert order.dropped == 2
    assert order.restarts == 1
