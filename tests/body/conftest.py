import pytest

from pipeline.body import load_body


@pytest.fixture(scope="session")
def body():
    """The default body, shared by the whole session (the first build on a fresh machine takes ~1-3 minutes)."""
    return load_body()
