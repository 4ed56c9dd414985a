import os

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture(scope="module")
def flap():
    """The paper's flap case (``_helpers.FLAP_PAPER``), one per test module."""
    import rotortrim
    from _helpers import FLAP_PAPER

    return rotortrim.models.flap(**FLAP_PAPER)
