"""The bone names the API checks poses against at submit are anny's own, in anny's order."""

import pytest

from pipeline.body.bones import ANNY_BONES


@pytest.mark.slow
def test_the_stored_bone_names_are_annys():
    from pipeline.body.pose import bone_labels  # loads anny (torch + warp)

    assert bone_labels() == ANNY_BONES
