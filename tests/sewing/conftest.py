import pytest


@pytest.fixture(scope="session")
def body():
    from pipeline.body import load_body

    return load_body()


@pytest.fixture(autouse=True)
def _sewn_templates_by_default(monkeypatch):
    """The suite's other jobs take the field template (tests/conftest.py); these are about the sewn one."""
    monkeypatch.setenv("GARMENTDREAMER_TEMPLATE_DEFAULT", "pattern")
