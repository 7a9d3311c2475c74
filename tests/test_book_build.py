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


def test_jobs_below_one_is_refused(build, capsys):
    with pytest.raises(SystemExit) as stop:
        build.main(["--jobs", "0"])
    assert stop.value.code == 2
    assert "--jobs must be at least 1, got 0" in capsys.readouterr().err


def _parallel_build_extension():
    spec = importlib.util.spec_from_file_location(
        "parallel_build", BUILD_PY.parent / "_ext" / "parallel_build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_extensions_without_metadata_are_declared_parallel_safe():
    from sphinx.extension import Extension

    ext = _parallel_build_extension()
    loaded = {name: Extension(name, None) for name in (*ext.DECLARED_SAFE, "other")}
    assert all(e.parallel_read_safe is None for e in loaded.values())  # what Sphinx warns of

    class App:
        extensions = loaded

    ext.declare_parallel_safe(App(), env=None, docnames=[])
    for name in ext.DECLARED_SAFE:
        assert loaded[name].parallel_read_safe is True
        assert loaded[name].parallel_write_safe is True
    assert loaded["other"].parallel_read_safe is None  # only the two named


def test_the_proof_domain_merges_its_empty_data_and_refuses_data_it_does_not_know():
    ext = _parallel_build_extension()
    domain = object.__new__(ext.ProofDomain)  # merge_domaindata reads nothing of the instance
    assert domain.merge_domaindata({"a"}, {"version": 0}) is None
    with pytest.raises(NotImplementedError, match=r"keeps \['objects'\].*--jobs 1"):
        domain.merge_domaindata({"a"}, {"version": 0, "objects": {"x": ("a", "thm")}})


def test_the_execution_cache_exists_before_the_parallel_build_starts(build, monkeypatch):
    # On a clean build each Sphinx process would create the cache's tables; all but the
    # first then fail, so build() makes the database before Sphinx forks its processes.
    import jupyter_book.sphinx
    from jupyter_cache.cache.db import DB_NAME

    seen = {}

    def build_sphinx(sourcedir, outputdir, **kwargs):
        seen["db"] = (build.CACHE / DB_NAME).is_file()
        seen["jobs"] = kwargs["jobs"]
        return 0

    monkeypatch.setattr(jupyter_book.sphinx, "build_sphinx", build_sphinx)
    assert build.build(jobs=2) == 0
    assert seen == {"db": True, "jobs": 2}
