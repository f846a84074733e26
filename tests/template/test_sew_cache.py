"""The sewing cache: a kept garment comes back as it was sewn, under a key that changes with anything the sewing
reads; entries are written whole, the least recently used go past the limit, and an unreadable entry is a miss."""

import os
import time

import numpy as np
import pytest

from pipeline.presets import TemplateConfig
from pipeline.pattern.sewing import PatternSewConfig
from pipeline.template import sew_cache
from pipeline.template.sewn import SewnTemplate


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GARMENTDREAMER_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv(sew_cache.FOLDER_ENV, raising=False)
    monkeypatch.delenv(sew_cache.ENTRIES_ENV, raising=False)


def _template(k: float) -> SewnTemplate:
    return SewnTemplate(vertices=np.full((4, 3), k), faces=np.array([[0, 1, 2], [0, 2, 3]]), openings=(),
                        pattern=None, sewn=None, metrics={"k": k})


def _key(**change) -> str:
    parts = dict(design={"kind": "t-shirt", "ease_m": 0.1}, spec={"prompt": "a red t-shirt"}, seed=0,
                 config=TemplateConfig(vertex_budget=3000), sew_config=PatternSewConfig(), body_key="reference")
    parts.update(change)
    return sew_cache.sew_key(**parts)


def test_a_kept_garment_comes_back_as_it_was():
    sew_cache.store_sewn(_key(), _template(1.5))
    back = sew_cache.load_sewn(_key())
    np.testing.assert_array_equal(back.vertices, np.full((4, 3), 1.5))
    assert back.metrics == {"k": 1.5}
    assert sew_cache.load_sewn(_key(seed=1)) is None


@pytest.mark.parametrize("change", [
    {"design": {"kind": "t-shirt", "ease_m": 0.11}}, {"spec": {"prompt": "a blue t-shirt"}}, {"seed": 1},
    {"config": TemplateConfig(vertex_budget=10000)}, {"sew_config": PatternSewConfig(settle_frames=30)},
    {"body_key": "heavier"},
])
def test_the_key_changes_with_everything_the_sewing_reads(change):
    assert _key(**change) != _key()


def test_the_key_changes_with_the_pipelines_source(monkeypatch):
    before = _key()
    monkeypatch.setattr(sew_cache, "code_fingerprint", lambda: "another version of the pattern library")
    assert _key() != before


def test_an_unreadable_entry_is_a_miss_and_is_written_over(tmp_path):
    folder = sew_cache.sew_cache_folder()
    folder.mkdir(parents=True)
    (folder / f"{_key()}.pickle").write_bytes(b"half an entr")
    assert sew_cache.load_sewn(_key()) is None
    sew_cache.store_sewn(_key(), _template(2.0))
    assert sew_cache.load_sewn(_key()).metrics == {"k": 2.0}
    assert not list(folder.glob("*.tmp")), "no temporary file left behind"


def test_the_least_recently_used_go_past_the_limit(monkeypatch):
    monkeypatch.setenv(sew_cache.ENTRIES_ENV, "2")
    now = time.time()
    for seed in range(2):
        sew_cache.store_sewn(_key(seed=seed), _template(seed))
        path = sew_cache.sew_cache_folder() / f"{_key(seed=seed)}.pickle"
        os.utime(path, (now - 100 + seed, now - 100 + seed))
    assert sew_cache.load_sewn(_key(seed=0)) is not None  # used now: seed 1 is the least recent
    sew_cache.store_sewn(_key(seed=2), _template(2))
    kept = {seed for seed in range(3) if sew_cache.load_sewn(_key(seed=seed)) is not None}
    assert kept == {0, 2}


def test_the_folder_is_the_cache_dirs_unless_named(tmp_path, monkeypatch):
    assert sew_cache.sew_cache_folder() == tmp_path / "sewn"
    monkeypatch.setenv(sew_cache.FOLDER_ENV, str(tmp_path / "elsewhere"))
    sew_cache.store_sewn(_key(), _template(1.0))
    assert (tmp_path / "elsewhere" / f"{_key()}.pickle").is_file()


def test_a_limit_of_nothing_turns_the_cache_off(monkeypatch):
    monkeypatch.setenv(sew_cache.ENTRIES_ENV, "0")
    sew_cache.store_sewn(_key(), _template(1.0))
    assert sew_cache.load_sewn(_key()) is None and not sew_cache.sew_cache_folder().exists()


@pytest.mark.parametrize("text", ["many", "-1"])
def test_a_bad_limit_is_named(monkeypatch, text):
    monkeypatch.setenv(sew_cache.ENTRIES_ENV, text)
    with pytest.raises(ValueError, match=sew_cache.ENTRIES_ENV):
        sew_cache.max_entries()
