"""The whole suite's order: the simulations first (their clock is virtual), then everything else as collected, so that
the compose show `.ci/run` runs alongside the suite overlaps no test that runs in real time (the networked ones)."""

import pytest


def pytest_collection_modifyitems(session: pytest.Session, config: pytest.Config, items: list[pytest.Item]) -> None:
    items.sort(key=lambda item: item.path.parent.name != "sim")  # (a stable sort: each part keeps its order)
