"""The book build script clears the execution cache exactly when the library changes."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

BUILD_PY = Path(__file__).resolve().parent.parent / "book" / "build.py"


@pytest.fixture
def build(tmp_path, monkeypatch):
    spec = importlib.util.spec_from_file_location("book_build", BUILD_PY)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "a.py").write_text("x = 1\n")
    out = tmp_path / "_build"
    monkeypatch.setattr(module, "LIB", lib)
    monkeypatch.setattr(module, "ROOT", tmp_path)
    monkeypatch.setattr(module, "BUILD", out)
    monkeypatch.setattr(module, "CACHE", out / ".jupyter_cache")
    monkeypatch.setattr(module, "DOCTREES", out / ".doctrees")
    monkeypatch.setattr(module, "HASH_FILE", out / ".lib-hash")
    return module


def _populate(build):
    for path in (build.CACHE, build.DOCTREES):
        path.mkdir(parents=True, exist_ok=True)
        (path / "marker").write_text("cached")


def test_first_build_writes_hash(build):
    build.refresh_cache()
    assert build.HASH_FILE.read_text().strip() == build.library_hash()


def test_unchanged_library_keeps_cache(build):
    build.refresh_cache()
    _populate(build)
    build.refresh_cache()
    assert (build.CACHE / "marker").exists() and (build.DOCTREES / "marker").exists()


def test_changed_library_clears_cache_and_environment(build):
    build.refresh_cache()
    _populate(build)
    (build.LIB / "a.py").write_text("x = 2\n")
    build.refresh_cache()
    assert not build.CACHE.exists() and not build.DOCTREES.exists()
    assert build.HASH_FILE.read_text().strip() == build.library_hash()


def test_new_module_changes_hash(build):
    before = build.library_hash()
    (build.LIB / "b.py").write_text("")
    assert build.library_hash() != before
