from __future__ import annotations

import pytest


@pytest.fixture
def faulty_manager(toy_manager):
    """The toy manager plus the faulty plugin package."""
    from . import faulty

    toy_manager.register(faulty, "faulty")
    return toy_manager
