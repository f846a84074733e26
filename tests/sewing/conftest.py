import pytest


@pytest.fixture(scope="session")
def body():
    from pipeline.body import load_body

    return load_body()
