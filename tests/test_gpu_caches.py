"""The named GPU caches are bounded LRU caches with hit/miss/eviction counts; eviction only costs a rebuild."""

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro.gpu import get_gpu
from chiaroscuro.gpu.cache import CACHE_SIZES, LruCache, format_cache_stats


def test_lru_evicts_least_recently_used_and_counts():
    cache = LruCache("probe", 3)
    for key in "abc":
        assert cache.get(key) is None  # 3 misses
        cache[key] = key.upper()
    assert cache.get("a") == "A"  # a becomes the most recently used: b is now the oldest
    assert "c" in cache  # a lookup by `in` counts and touches too
    cache["d"] = "D"
    assert cache.keys() == ["a", "c", "d"]  # b went first
    assert "b" not in cache
    cache["e"] = "E"  # a is the oldest now
    assert cache.keys() == ["c", "d", "e"]
    assert cache.stats() == {"entries": 3, "size": 3, "hits": 2, "misses": 4, "evictions": 2}
    cache.resize(1)
    assert cache.keys() == ["e"] and cache.evictions == 4
    with pytest.raises(KeyError):
        cache["c"]


def test_storing_an_existing_key_refreshes_it_without_eviction():
    cache = LruCache("probe", 2)
    cache["a"], cache["b"] = 1, 2
    cache["a"] = 3
    cache["c"] = 4
    assert cache.keys() == ["a", "c"] and cache["a"] == 3 and cache.evictions == 1


def test_bad_size_is_refused():
    with pytest.raises(ValueError, match="at least 1"):
        LruCache("probe", 0)


def test_device_caches_are_named_lru_caches_with_stats():
    gpu = get_gpu()
    cache = gpu.cache("render_pipelines")
    assert isinstance(cache, LruCache) and cache.size == CACHE_SIZES["render_pipelines"]
    assert gpu.cache("render_pipelines") is cache
    renderer = cs.Renderer(48, 32)
    scene = cs.demo_scene("spheres")
    # HDR + present: the present pass looks its pipeline up every frame (a direct frame replays its bundles only).
    recipe = cs.Recipe(direct=False)
    renderer.render(scene, scene.camera, recipe).image_array()
    before = gpu.cache_stats()["render_pipelines"]
    renderer.render(scene, scene.camera, recipe).image_array()
    after = gpu.cache_stats()["render_pipelines"]
    # the second frame finds every pipeline the first one built
    assert after["hits"] > before["hits"] and after["misses"] == before["misses"]
    line = format_cache_stats(gpu.cache_stats())
    assert "\n" not in line and f"render_pipelines {after['hits']}/{after['misses']}/" in line


@pytest.mark.parametrize("surface", ["bump-map", "normal-map"])
def test_a_surface_map_is_uploaded_once(surface):
    """A material's maps become GPU textures once: the next frame finds them (and the draw's bind group) in the
    caches instead of uploading the height field again every frame."""
    gpu = get_gpu()
    height = np.add.outer(np.linspace(0, 1, 16), np.linspace(0, 1, 16)).astype(np.float32) / 2
    extra = dict(surface=cs.BumpMap(height, 0.05)) if surface == "bump-map" else dict(normal_map=np.full((8, 8, 3), 0.6))
    scene = cs.Scene()
    scene.add(cs.Mesh.plane((2, 2)), material=cs.Material(**extra))
    scene.add_light(cs.DirectionalLight(direction=(0.3, -1, -0.2)))
    renderer = cs.Renderer(32, 24)
    camera = cs.Camera.look_at((0, 2, 1.5), (0, 0, 0))
    renderer.render(scene, camera).image_array()
    before = gpu.cache_stats()["surface_maps"]
    for _ in range(3):
        renderer.render(scene, camera).image_array()
    after = gpu.cache_stats()["surface_maps"]
    assert after["misses"] == before["misses"] and after["hits"] > before["hits"]


SHRUNK = ("render_pipelines", "compute_pipelines", "shader_modules", "bind_group_layouts", "samplers")


@pytest.mark.parametrize("recipe", [
    cs.Recipe(),
    cs.Recipe(shadows="map", shading="toon"),
    cs.Recipe(shadows="volumes", npr_edges=True, contours=True),
], ids=["blinn-phong", "shadow-map+toon", "volumes+edges+contours"])
def test_a_render_after_eviction_gives_the_same_pixels(recipe):
    gpu = get_gpu()
    scene = cs.demo_scene("spheres")
    renderer = cs.Renderer(64, 48)
    reference = renderer.render(scene, scene.camera, recipe).image_array().copy()
    caches = [gpu.cache(name) for name in SHRUNK]
    sizes = [c.size for c in caches]
    evicted = sum(c.evictions for c in caches)
    try:
        for c in caches:
            c.resize(1)  # every pipeline, module, layout and sampler but the last one used is dropped
        again = renderer.render(scene, scene.camera, recipe).image_array()
        assert sum(c.evictions for c in caches) > evicted  # the frame really rebuilt what it needed
    finally:
        for c, size in zip(caches, sizes):
            c.resize(size)
    np.testing.assert_array_equal(again, reference)


def test_threads_storing_into_one_small_cache():
    """Renderers in several threads share a device's caches: concurrent stores and evictions stay consistent."""
    import sys
    import threading

    cache = LruCache("probe", 8)
    errors = []

    def work(offset):
        try:
            for i in range(2000):
                key = (offset, i % 40)
                if cache.get(key) is None:
                    cache[key] = i
        except Exception as exc:  # a "dictionary changed size during iteration" would land here
            errors.append(exc)

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as possible
    try:
        threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert not errors and len(cache) == 8  # (the counts are statistics: += from threads may drop one)
