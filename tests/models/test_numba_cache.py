"""Compiled kernels are cached in a folder keyed by every kernel source."""

import numba

from armlab.models import numba_cache


def test_cache_folder_is_keyed_by_the_kernel_sources():
    import armlab.models.kernels.rnea  # noqa: F401  (decorates with the cache dir)

    digest = numba_cache.kernel_digest()
    assert numba.config.CACHE_DIR.endswith(f"numba-{digest}")
    assert all(p.exists() for p in numba_cache.KERNEL_SOURCES)


def test_digest_changes_when_a_source_changes(tmp_path, monkeypatch):
    copies = []
    for src in numba_cache.KERNEL_SOURCES:
        dst = tmp_path / src.name
        dst.write_bytes(src.read_bytes())
        copies.append(dst)
    monkeypatch.setattr(numba_cache, "KERNEL_SOURCES", tuple(copies))
    before = numba_cache.kernel_digest()
    copies[0].write_bytes(copies[0].read_bytes() + b"\n# edited\n")
    assert numba_cache.kernel_digest() != before


def test_every_kernel_module_is_listed():
    """A module that compiles with armlab's njit (or inlines from one that does) must be
    in the cache key, or an edit of it could leave stale kernels behind."""
    package = numba_cache._PACKAGE
    users = {p.resolve() for p in package.rglob("*.py")
             if "numba_cache import njit" in p.read_text()}
    assert users, "no kernel module found"
    assert users == {p.resolve() for p in numba_cache.KERNEL_SOURCES}
