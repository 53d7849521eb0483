"""The disk cache of bakes (issue #8): entries that cannot lie, private folders, atomic writes, and a bake
that survives a cache it cannot use.  Every case runs for both cached bakes: occlusion intervals and
ambient occlusion.

The reference for "the right result" is the same bake made with cache=False (it never reads or writes
the disk); the bakes themselves are checked against analytic and ray-cast oracles in
tests/shadows/test_intervals.py and tests/ambient/.  Damage is done with numpy and the file system only.
"""

from __future__ import annotations

import io
import os
import stat
import warnings
from pathlib import Path

import numpy as np
import pytest

from chiaroscuro.bake import bake_intervals, load_intervals
from chiaroscuro.bake.ambient import bake_ambient_occlusion
from chiaroscuro.cli import main
from chiaroscuro.errors import CacheWarning, InputError

from ambient.test_ambient import _occluded_plane_scene
from shadows.test_intervals import caster_scene


def _bake_intervals(scene, cache=True):
    return bake_intervals(scene, 16, 32, cache=cache, progress=False)


def _bake_ambient(scene, cache=True):
    return bake_ambient_occlusion(scene, rays=16, cache=cache, progress=False)


def _interval_values(bake):
    return [a for o in bake.objects for a in (o.rise, o.fall)]


def _ambient_values(bake):
    return [a for o in bake.objects for a in (o.accessibility, o.bent_normals)]


#: name: (its scene, its bake of a scene, its cache subfolder, the arrays that must be right, a payload array to alter)
BAKES = {
    "intervals": (caster_scene, _bake_intervals, "intervals", _interval_values, "fall0"),
    "ambient": (_occluded_plane_scene, _bake_ambient, "ambient", _ambient_values, "access0"),
}


@pytest.fixture(params=sorted(BAKES))
def kind(request):
    """(a bake of the test scene: bake(cache=True), its cache subfolder, its values, an array to alter)."""
    make_scene, bake_scene, folder, values, name = BAKES[request.param]
    return (lambda cache=True: bake_scene(make_scene(), cache)), folder, values, name


def _intervals(cache=True):
    return _bake_intervals(caster_scene(), cache)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("CHIAROSCURO_CACHE", str(folder))
    return folder


def _assert_same(values, bake, reference):
    for got, want in zip(values(bake), values(reference), strict=True):
        np.testing.assert_array_equal(got, want)


def _cache_warnings(record):
    return [w for w in record if issubclass(w.category, CacheWarning)]


def _bake_recording(bake):
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        result = bake()
    return result, _cache_warnings(record)


def _entry(cache, folder) -> Path:
    (entry,) = (cache / folder).iterdir()
    return entry


def test_a_truncated_entry_is_baked_again(kind, cache):
    bake, folder, values, _ = kind
    first = bake()
    entry = _entry(cache, folder)
    data = entry.read_bytes()
    entry.write_bytes(data[: len(data) // 2])  # an interrupted copy, a full disk
    again, warned = _bake_recording(bake)
    assert not again.from_cache and again.rays_cast == first.rays_cast
    assert len(warned) == 1 and "damaged" in str(warned[0].message) and str(entry) in str(warned[0].message)
    _assert_same(values, again, bake(cache=False))
    # the bad entry was overwritten by a good one
    third, warned = _bake_recording(bake)
    assert third.from_cache and third.rays_cast == 0 and not warned
    _assert_same(values, third, first)


def test_an_entry_with_the_right_key_and_altered_content_is_baked_again(kind, cache):
    bake, folder, values, name = kind
    first = bake()
    entry = _entry(cache, folder)
    with np.load(entry, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    original = arrays[name].copy()
    arrays[name] = (arrays[name] * 0.5).astype(arrays[name].dtype)  # every other array, the key included, kept
    assert not np.array_equal(arrays[name], original)
    np.savez_compressed(entry, **arrays)
    again, warned = _bake_recording(bake)
    assert not again.from_cache and again.rays_cast == first.rays_cast
    assert len(warned) == 1 and "damaged" in str(warned[0].message)
    _assert_same(values, again, bake(cache=False))
    third, warned = _bake_recording(bake)
    assert third.from_cache and not warned
    _assert_same(values, third, first)


@pytest.mark.parametrize("name", sorted(BAKES))
def test_an_entry_for_another_key_under_this_name_is_baked_again(name, cache):
    """A valid entry of other content renamed to this key's file name is not taken for it."""
    make_scene, bake_scene, folder, values, _ = BAKES[name]
    bake_scene(make_scene())
    (entry,) = (cache / folder).iterdir()
    other = make_scene()
    other.objects[1].transform = other.objects[1].transform @ np.diag([1.0, 0.5, 1.0, 1.0])  # a flatter occluder
    bake_scene(other)
    (other_entry,) = [p for p in (cache / folder).iterdir() if p != entry]
    other_entry.replace(entry)  # the other scene's entry, under this scene's key
    again, warned = _bake_recording(lambda: bake_scene(make_scene()))
    assert not again.from_cache and len(warned) == 1 and "baked for other content" in str(warned[0].message)
    _assert_same(values, again, bake_scene(make_scene(), cache=False))


def test_cache_folders_are_private_under_umask_000(kind, cache):
    bake, folder, _, _ = kind
    nested = cache / "a" / "b"
    os.environ["CHIAROSCURO_CACHE"] = str(nested)  # the fixture's monkeypatch restores it
    old = os.umask(0)
    try:
        bake()
    finally:
        os.umask(old)
    for path in (cache, cache / "a", nested, nested / folder):
        assert stat.S_IMODE(path.stat().st_mode) == 0o700, path
    (entry,) = (nested / folder).iterdir()
    assert stat.S_IMODE(entry.stat().st_mode) == 0o600


def test_an_existing_cache_subfolder_is_made_private(kind, cache):
    bake, folder, _, _ = kind
    (cache / folder).mkdir(parents=True)
    os.chmod(cache / folder, 0o777)
    bake()
    assert stat.S_IMODE((cache / folder).stat().st_mode) == 0o700


@pytest.fixture
def unwritable_cache(tmp_path, monkeypatch):
    """A cache path no one can create (its parent is a regular file): chmod does not stop root."""
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("CHIAROSCURO_CACHE", str(blocker / "cache"))
    return blocker


def test_an_unwritable_cache_still_gives_the_bake_with_one_warning(kind, unwritable_cache):
    bake, _, values, _ = kind
    result, warned = _bake_recording(bake)
    assert not result.from_cache and result.rays_cast > 0
    assert len(warned) == 1 and "CHIAROSCURO_CACHE" in str(warned[0].message)
    _assert_same(values, result, bake(cache=False))
    assert unwritable_cache.read_text() == "not a folder"


def test_the_cli_bake_writes_its_file_when_the_cache_is_unwritable(unwritable_cache, tmp_path, capsys):
    out = tmp_path / "sundial.npz"
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        code = main(["bake", "intervals", "sundial", "-o", str(out), "--resolution", "16", "--steps", "16"])
    _, err = capsys.readouterr()
    assert code == 0 and "Traceback" not in err
    # The CLI shows the library's warnings as one line each: exactly one, about the cache.
    lines = [line for line in err.splitlines() if line.startswith("chiaroscuro: warning:")]
    assert len(lines) == 1 and "CHIAROSCURO_CACHE" in lines[0], err
    assert not any("CacheWarning" in line for line in err.splitlines()), err  # not Python's file:line form
    bake = load_intervals(out)
    assert bake.resolution == 16 and bake.steps == 16 and bake.rays_cast > 0


def _savez_that_fails_midway(monkeypatch, error):
    """np.savez_compressed writes half of the real file, then fails as a full disk or a Ctrl-C would."""
    real = np.savez_compressed

    def failing(file, *args, **kwargs):
        buf = io.BytesIO()
        real(buf, *args, **kwargs)
        data = buf.getvalue()
        file.write(data[: len(data) // 2])
        raise error

    monkeypatch.setattr(np, "savez_compressed", failing)


def test_a_write_failing_midway_leaves_no_entry(kind, cache, monkeypatch):
    bake, folder, values, _ = kind
    _savez_that_fails_midway(monkeypatch, OSError(28, "No space left on device"))
    result, warned = _bake_recording(bake)
    assert len(warned) == 1 and "no space left" in str(warned[0].message).lower()
    assert not list((cache / folder).iterdir())  # neither an entry nor a temporary file
    monkeypatch.undo()
    _assert_same(values, result, bake(cache=False))


def test_a_crash_midway_leaves_the_old_entry(kind, cache, monkeypatch):
    bake, folder, _, _ = kind
    bake()
    entry = _entry(cache, folder)
    damaged = entry.read_bytes()[:100]
    entry.write_bytes(damaged)  # so the next bake rewrites the entry
    _savez_that_fails_midway(monkeypatch, KeyboardInterrupt())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CacheWarning)
        with pytest.raises(KeyboardInterrupt):
            bake()
    assert list((cache / folder).iterdir()) == [entry] and entry.read_bytes() == damaged


def test_saving_a_bake_file_is_atomic_and_follows_the_umask(tmp_path, cache, monkeypatch):
    bake = _intervals()
    out = tmp_path / "out.npz"
    old = os.umask(0o022)
    try:
        bake.save(out)
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o644  # a user's file, not a private cache entry
    before = out.read_bytes()
    _savez_that_fails_midway(monkeypatch, OSError(28, "No space left on device"))
    with pytest.raises(OSError):
        bake.save(out)
    assert out.read_bytes() == before and sorted(tmp_path.iterdir()) == sorted([out, cache])


@pytest.mark.parametrize("damage", ["truncate", "alter"])
def test_loading_a_damaged_bake_file_is_a_clear_error(tmp_path, cache, damage):
    out = tmp_path / "out.npz"
    _intervals().save(out)
    if damage == "truncate":
        out.write_bytes(out.read_bytes()[:-200])
    else:
        with np.load(out, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        arrays["rise0"] = arrays["rise0"] + np.float16(0.25)
        np.savez_compressed(out, **arrays)
    with pytest.raises(InputError, match="bake again") as info:
        load_intervals(out)
    assert str(out) in str(info.value)


def test_the_cli_bake_into_an_unwritable_file_is_a_clear_error(cache, tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    code = main(["bake", "intervals", "sundial", "-o", str(blocker / "out.npz"), "--resolution", "16", "--steps", "16"])
    _, err = capsys.readouterr()
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    # refused before any ray is cast (cli.check_output_file): nothing baked, nothing cached, the file untouched
    assert "cannot write the bake's output file" in err and "is a file, not a folder" in err
    assert blocker.read_text() == "not a folder"
    code = main(["bake", "intervals", "sundial", "-o", str(tmp_path / "out.npz"), "--resolution", "16", "--steps", "16"])
    assert code == 0 and "rays in" in capsys.readouterr().out  # baked now, not from the cache
