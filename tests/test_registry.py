"""The technique registry (render/registry.py): one record per technique folder, read by the renderer, CLI,
gallery and bench; options objects; a technique added by registering one record."""

import ast
import math
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import chiaroscuro as cs
from chiaroscuro import bench, gallery, techniques
from chiaroscuro.cli import main
from chiaroscuro.render import registry
from chiaroscuro.render.context import POST, Stage
from chiaroscuro.render.recipe import Options, recipe_from_techniques

TECHNIQUES_DIR = Path(techniques.__file__).parent
FOLDERS = ("shadows", "csg", "multipass", "environment", "npr", "ambient")


# -- the records ---------------------------------------------------------------------------------------------
def test_one_record_per_technique_folder_and_all_registered():
    import importlib

    folders = sorted(p.name for p in TECHNIQUES_DIR.iterdir() if (p / "__init__.py").is_file())
    assert set(FOLDERS) <= set(folders)
    for folder in folders:  # each folder's record, named after it, is in the central list
        record = importlib.import_module(f"chiaroscuro.techniques.{folder}").TECHNIQUE
        assert record.name == folder and record in techniques.RECORDS
    assert len(techniques.RECORDS) == len(folders)
    assert registry.records()[0] is registry.CORE and registry.records()[1:] == techniques.RECORDS


def test_every_record_is_well_formed_and_its_names_unique():
    for record in registry.records():
        assert record.problems() == [], record.name
        others = [r for r in registry.records() if r is not record]
        assert registry._clashes(record, others) == [], record.name
        for options in record.options:
            assert issubclass(options, Options) and options.__dataclass_params__.frozen, options
    for what in (registry.cards(), registry.demos().values()):
        names = [x.name for x in what]
        assert len(names) == len(set(names))


def test_every_card_bench_row_and_cli_name_resolves():
    names, demos, views = registry.cli_names(), registry.demo_scene_names(), gallery.view_names()
    for card in registry.cards():
        assert card.scene in demos and set(card.techniques) <= set(names) and card.view in views, card
        recipe_from_techniques(card.techniques)
    for row in registry.bench_rows():
        assert row.scene in demos and set(row.techniques) <= set(names), row
        recipe_from_techniques(row.techniques)
    for name, (description, changes) in names.items():
        assert description and isinstance(recipe_from_techniques([name]), cs.Recipe), name
    assert all(callable(f) for f in registry.bench_figures())


def test_the_public_names_read_the_registry():
    assert dict(cs.TECHNIQUES) == registry.cli_names()
    assert list(gallery.CARDS) == registry.cards() and list(bench.BENCH_ROWS) == registry.bench_rows()
    assert list(bench.BENCH_FIGURES) == registry.bench_figures() and dict(gallery.DEBUG_VIEWS) == registry.debug_views()
    assert cs.demo_scene_names() == registry.demo_scene_names() and "sundial" in cs.demo_scene_names()
    assert registry.stage_providers() == [p for r in registry.records() for p in r.stages]


def test_the_techniques_command_lists_every_cli_name(capsys):
    assert main(["techniques"]) == 0
    listed = capsys.readouterr().out
    for record in registry.records():
        assert f"{record.name}:" in listed
    for name, (description, _) in registry.cli_names().items():
        assert f"  {name} " in listed and description in listed, name
    # choices a material makes itself have no -t name, but are listed under their record
    assert "surface 'normal-map', surface 'bump-map', surface 'parallax', surface 'distance-map'" in listed
    assert "brdf 'toon'" in listed


def test_frame_drivers_are_chosen_by_the_recipe():
    assert registry.frame_driver(cs.Recipe()) is None
    assert registry.frame_driver(cs.Recipe(samples=4)) is techniques.multipass.TECHNIQUE.frame_driver
    assert registry.frame_driver(cs.Recipe(shutter=0.1)) is techniques.multipass.TECHNIQUE.frame_driver
    rival = registry.Technique("rival driver", frame_driver=registry.FrameDriver("a rival", lambda r: r.samples > 1, None))
    with registry.registered(rival):
        with pytest.raises(cs.InputError, match="two frame drivers"):
            registry.frame_driver(cs.Recipe(samples=4))
        assert registry.frame_driver(cs.Recipe()) is None


def test_a_record_that_takes_a_name_already_taken_is_refused():
    for clash in (registry.Technique("shadows"), registry.Technique("x", cli_names={"toon": ("again", {})}),
                  registry.Technique("x", cards=(registry.Card("toon", "again", "npr"),))):
        with pytest.raises(cs.InputError, match="is taken"):
            registry.register(clash)
    assert registry.records()[1:] == techniques.RECORDS
    with pytest.raises(cs.InputError, match="not callable"):
        registry.Technique("bad", stages=("not a function",))


def _imported_modules(path: Path, package: str):
    """Absolute names of the modules a source file imports (relative imports resolved against `package`)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            base = base[: len(base) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            yield module
            yield from (f"{module}.{a.name}" for a in node.names)


def test_no_technique_imports_gallery_bench_cli_or_viewer():
    forbidden = tuple(f"chiaroscuro.{m}" for m in ("gallery", "bench", "cli", "viewer"))
    root = TECHNIQUES_DIR.parent.parent
    found = []
    for path in TECHNIQUES_DIR.rglob("*.py"):
        module = ".".join(path.relative_to(root).with_suffix("").parts)
        package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
        found += [f"{module} imports {m}" for m in _imported_modules(path, package)
                  if m in forbidden or m.startswith(tuple(f + "." for f in forbidden))]
    assert found == []


def test_the_import_check_sees_relative_and_lazy_imports(tmp_path):
    """The check above fails on the ways a technique could import the gallery (so it can fail)."""
    source = tmp_path / "probe.py"
    source.write_text("from ...gallery import Card\ndef f():\n    from ... import bench\n    import chiaroscuro.cli\n")
    found = set(_imported_modules(source, "chiaroscuro.techniques.npr"))
    assert {"chiaroscuro.gallery", "chiaroscuro.bench", "chiaroscuro.cli"} <= found


def test_techniques_use_no_private_renderer_method():
    found = [f"{p.relative_to(TECHNIQUES_DIR)}: {line.strip()}" for p in TECHNIQUES_DIR.rglob("*.py")
             for line in p.read_text(encoding="utf-8").splitlines() if "renderer._" in line]
    assert found == []


# -- options objects -----------------------------------------------------------------------------------------
EQUIVALENT = [
    (dict(shadows=cs.ShadowMap(size=1024, pcf=5, bias=8.0, slope_bias=1.0)),
     dict(shadows="map", shadow_map_size=1024, shadow_pcf=5, shadow_bias=8.0, shadow_slope_bias=1.0)),
    (dict(shadows=cs.ShadowVolumes(silhouettes="gpu", zpass=False)), dict(shadows="volumes", volume_silhouettes="gpu")),
    (dict(shadows=cs.ShadowVolumes(silhouettes="compute", zpass=True)),
     dict(shadows="volumes-zpass", volume_silhouettes="compute")),
    (dict(shadows=cs.PlanarShadows(opacity=0.5)), dict(shadows="planar", planar_opacity=0.5)),
    (dict(shadows=cs.OcclusionIntervals(sun_time=0.3, sun_angular_size=0.05)),
     dict(shadows="intervals", sun_time=0.3, sun_angular_size=0.05)),
    (dict(shadows=(cs.ShadowMap(size=512), None, cs.PlanarShadows(opacity=0.6))),
     dict(shadows=("map", None, "planar"), shadow_map_size=512, planar_opacity=0.6)),
    (dict(ambient_occlusion=cs.AmbientOcclusion(rays=64, distance=1.5)),
     dict(ambient_occlusion=True, ambient_occlusion_rays=64, ambient_occlusion_distance=1.5)),
    (dict(npr_edges=cs.Edges(threshold=0.5, width=2)), dict(npr_edges=True, edge_threshold=0.5, edge_width=2)),
    (dict(contours=cs.Contours(width=3.0)), dict(contours=True, contour_width=3.0)),
    (dict(csg=cs.Csg(algorithm="scs")), dict(csg="scs")),
]


@pytest.mark.parametrize("options, flat", EQUIVALENT, ids=lambda v: repr(v)[:40])
def test_options_objects_mean_the_flat_fields(options, flat):
    recipe = cs.Recipe(**options)
    assert recipe == cs.Recipe(**flat)
    assert cs.Recipe().with_(**options) == cs.Recipe(**flat)
    for value in options.values():
        for option in (value if isinstance(value, tuple) else (value,)):
            if option is not None and type(option) is not cs.ShadowVolumes:  # zpass lives in the shadows name
                assert recipe.option(type(option)) == option


def test_options_objects_given_positionally():
    recipe = cs.Recipe(cs.Accumulation(samples=8, aperture=0.1, focus_distance=5.0, shutter=0.2), cs.ShadowMap(size=256))
    assert recipe == cs.Recipe(samples=8, aperture=0.1, focus_distance=5.0, shutter=0.2, shadows="map", shadow_map_size=256)
    assert cs.Recipe().with_(cs.Accumulation(samples=4)).samples == 4
    assert cs.Recipe(shadows="map", shadow_map_size=1024) == cs.Recipe(shadows=cs.ShadowMap(size=1024))  # the old way


def test_options_defaults_are_the_recipes():
    recipe_defaults = {f.name: f.default for f in fields(cs.Recipe)}
    for options in registry.options_classes():
        made = options()
        for attr, flat in options.FLAT.items():
            assert getattr(made, attr) == recipe_defaults[flat], (options.__name__, attr)


BAD_OPTIONS = [
    (lambda: cs.ShadowMap(size=0), "ShadowMap.size"), (lambda: cs.ShadowMap(size=2.5), "ShadowMap.size"),
    (lambda: cs.ShadowMap(pcf=2), "ShadowMap.pcf"), (lambda: cs.ShadowMap(bias=math.nan), "ShadowMap.bias"),
    (lambda: cs.ShadowVolumes(silhouettes="magic"), "ShadowVolumes.silhouettes"),
    (lambda: cs.ShadowVolumes(zpass="yes"), "ShadowVolumes.zpass"),
    (lambda: cs.PlanarShadows(opacity=1.5), "PlanarShadows.opacity"),
    (lambda: cs.PlanarShadows(opacity=math.nan), "PlanarShadows.opacity"),
    (lambda: cs.OcclusionIntervals(sun_time=2.0), "OcclusionIntervals.sun_time"),
    (lambda: cs.OcclusionIntervals(sun_angular_size=0.0), "OcclusionIntervals.sun_angular_size"),
    (lambda: cs.AmbientOcclusion(rays=0), "AmbientOcclusion.rays"),
    (lambda: cs.AmbientOcclusion(distance=-1.0), "AmbientOcclusion.distance"),
    (lambda: cs.Accumulation(samples=0), "Accumulation.samples"), (lambda: cs.Accumulation(samples=True), "Accumulation.samples"),
    (lambda: cs.Accumulation(aperture=-0.1), "Accumulation.aperture"),
    (lambda: cs.Accumulation(focus_distance=0.0), "Accumulation.focus_distance"),
    (lambda: cs.Accumulation(shutter=math.inf), "Accumulation.shutter"),
    (lambda: cs.Edges(threshold=0.0), "Edges.threshold"), (lambda: cs.Edges(width=0), "Edges.width"),
    (lambda: cs.Contours(width=100.0), "Contours.width"),
    (lambda: cs.Csg(algorithm="fast"), "Csg.algorithm"),
    # misplaced or contradicting objects
    (lambda: cs.Recipe(csg=cs.ShadowMap()), "ShadowMap goes in Recipe(shadows="),
    (lambda: cs.Recipe(shadows=(cs.Csg(),)), "not a shadow technique"),
    (lambda: cs.Recipe(shadows=cs.ShadowMap(size=1024), shadow_map_size=512), "give one"),
    (lambda: cs.Recipe(shadows=(cs.ShadowMap(size=1024), cs.ShadowMap(size=512))), "one value per frame"),
    (lambda: cs.Recipe(cs.ShadowMap(), shadows="volumes"), "give one"),
    (lambda: cs.Recipe(options=("toon",)), "options objects"),
]


@pytest.mark.parametrize("make, words", BAD_OPTIONS, ids=[w for _, w in BAD_OPTIONS])
def test_bad_options_are_one_sentence(make, words):
    with pytest.raises(cs.InputError) as caught:
        make()
    message = str(caught.value)
    assert words in message and "\n" not in message and message.count(". ") == 0, message


def test_the_recipe_still_names_its_own_fields():
    for bad, field in ((dict(shadow_map_size=0), "shadow_map_size"), (dict(planar_opacity=2.0), "planar_opacity"),
                       (dict(edge_width=0), "edge_width"), (dict(samples=0), "samples"), (dict(csg="fast"), "CSG algorithm")):
        with pytest.raises(cs.InputError, match=field):
            cs.Recipe(**bad)


# -- a technique added by registering one record ---------------------------------------------------------------
GREY = 0.5  # present.wgsl's fs_floor colour


def _srgb(linear):
    """The sRGB transfer function (IEC 61966-2-1), for the toy's expected 8-bit value."""
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


def _toy_record():
    from dataclasses import dataclass

    from chiaroscuro.gpu.pipelines import render_pipeline
    from chiaroscuro.gpu.state import FULLSCREEN

    @dataclass(frozen=True)
    class ToyGrey(Options):
        """A toy technique's options, kept whole in Recipe.options."""

    def encode(ctx):
        pipeline = render_pipeline(ctx.gpu, "render/present.wgsl", FULLSCREEN, (ctx.targets.color_format,), None, (),
                                   vertex_layouts=(), vertex_entry="vs_fullscreen", fragment_entry="fs_floor")
        rp = ctx.begin_render_pass("toy grey", depth=False)
        rp.set_pipeline(pipeline)
        rp.draw(3)
        rp.end()

    def toy_stages(recipe, scene):
        return [Stage("toy grey", POST, encode)] if recipe.option(ToyGrey) else []

    return ToyGrey, registry.Technique(
        "toy", options=(ToyGrey,), stages=(toy_stages,),
        cli_names={"toy-grey": ("a toy post effect: every pixel grey", {"options": (ToyGrey(),)})},
        cards=(registry.Card("toy-grey", "Toy grey", "toy-scene", ("blinn-phong", "toy-grey")),),
        demos=(cs.scene.demos.Demo("toy-scene", "the spheres scene, for the toy", cs.scene.demos.CORE_DEMOS[2].build),),
    )


def test_a_new_technique_is_one_record(tmp_path, capsys):
    ToyGrey, toy = _toy_record()
    renderer = cs.Renderer(48, 32)
    with registry.registered(toy):
        assert "toy-grey" in cs.TECHNIQUES and "toy-scene" in cs.demo_scene_names()
        assert [c.name for c in gallery.CARDS][-1] == "toy-grey"
        recipe = recipe_from_techniques(["blinn-phong", "toy-grey"])
        assert recipe.option(ToyGrey) == ToyGrey()
        scene = cs.demo_scene("toy-scene")
        frame = renderer.render(scene, scene.camera, recipe)
        assert frame.passes[-1] == "toy grey"
        np.testing.assert_array_equal(frame.color[..., :3], GREY)
        card = gallery.CARDS[-1]
        words = card.command(48, 32).split()
        words[words.index("-o") + 1] = str(tmp_path / "toy.png")
        assert main(words[1:]) == 0
        image = np.asarray(Image.open(tmp_path / "toy.png").convert("RGB"), np.int64)
        assert np.abs(image - np.round(255 * _srgb(GREY))).max() <= 1
        plain = renderer.render(scene, scene.camera, cs.Recipe())
        assert "toy grey" not in plain.passes
    assert "toy-grey" not in cs.TECHNIQUES and "toy-scene" not in cs.demo_scene_names()
    assert main(["render", "spheres", "-t", "toy-grey", "-o", str(tmp_path / "gone.png")]) == 2
    assert "unknown technique 'toy-grey'" in capsys.readouterr().err and not (tmp_path / "gone.png").exists()


def test_every_slot_a_record_brings_compiles_with_the_default_slots():
    """A slot drops into the forward fragment: each record's Slot, assembled with the defaults of the other
    kinds, compiles (naga validates the module: its functions match slot_interface.wgsl's)."""
    from chiaroscuro.gpu import get_gpu
    from chiaroscuro.gpu.shaders import shader_module
    from chiaroscuro.render import registry
    from chiaroscuro.render.shading import DEFAULT_FILLS, SLOT_KINDS, SlotFill, shader_of

    slots = registry.slots()
    assert {s.kind for s in slots} >= {"brdf", "ambient", "environment", "visibility"}
    gpu = get_gpu()
    for slot in slots:
        fills = tuple(SlotFill(slot) if kind == slot.kind else DEFAULT_FILLS[kind] for kind in SLOT_KINDS)
        assert shader_module(gpu, shader_of(fills)) is not None, slot.name


def test_a_material_choice_no_record_implements_is_one_sentence():
    from chiaroscuro.scene.material import Brdf

    class Velvet(Brdf):
        slot_name = "velvet"

    scene = cs.Scene()
    scene.add(cs.Mesh.uv_sphere(1.0, 16, 8, name="ball"), material=cs.Material(brdf=Velvet()))
    scene.add_light(cs.DirectionalLight(direction=(0, -1, 0)))
    with pytest.raises(cs.InputError, match="no technique implements the brdf 'velvet' of the material of 'ball'"):
        cs.Renderer(32, 32).render(scene, cs.Camera.look_at((0, 0, 4), (0, 0, 0)))
