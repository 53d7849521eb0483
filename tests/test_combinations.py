"""The combination matrix of issue 9 ("Done when"): every pair of the shading techniques, and a sample of
triples, rendered on one small scene with no error and no silently dropped term, plus oracle compositions.

The set (MEMBERS): blinn-phong, toon, mirror reflection, refraction with dispersion, environment lighting,
baked AO, the five shadow techniques, CSG by Goldfeather and by SCS, AA (4 sub-frames), Sobel edges and
contours.  Material-level members (reflection, refraction, environment lighting) set the material of the
probe sphere and of the CSG object; the others are Recipe choices.  How a set of members becomes a
(scene, recipe) is `realise`:

- the shading members are the two values of one choice: "blinn-phong" present means "not toon";
- shadow members are given to the lights: "intervals" to the sun (light 0, the only light it can shadow),
  the others in MEMBERS order to the free lights (the sun, then the spot light);
- a CSG member puts the CSG object (box − sphere) into the scene and chooses its algorithm.

Checks, all with the pixel masks of CPU oracles that share no code with the renderer (reference.raycast /
.shadows / .csg: embree casts of the scene with the CSG object's exact manifold3d Boolean in its place):

1. pairs and triples: each member X of a set S changes the frame where it should, against the frame of S
   without X (`member_effect`, thresholds in EFFECT);
2. exact compositions: AO's change is the same under toon and Blinn-Phong; a shadow leaves lit pixels
   alone and makes shadowed ones the frame with that light switched off, whatever the BRDF or material;
   reflection adds r·(env(R) − local) whatever the BRDF;
3. oracle compositions against numpy: AO + environment lighting (albedo·A·E(B), E by quadrature of the
   sky function, A and B from the embree bake at the hit points), toon + reflection, Fresnel + refraction
   with dispersion, CSG × toon and CSG × reflection;
4. the combinations that stay refused, each with its sentence.

Run with ``pytest -s`` to see the measured figures.
"""

from __future__ import annotations

import itertools
import math
import random

import numpy as np
import pytest

import chiaroscuro as cs
from chiaroscuro import math3d
from chiaroscuro.bake import SunPath, bake_intervals
from chiaroscuro.bake.ambient import bake_ambient_occlusion
from chiaroscuro.errors import InputError
from chiaroscuro.reference import raycast as rc
from chiaroscuro.reference import shading as ref_shading
from chiaroscuro.reference import subsurface as subsurface_reference
from chiaroscuro.reference.csg import boolean_mesh
from chiaroscuro.reference.shadows import accessibility_raycast, boundary_band, visibility_raycast
from chiaroscuro.render import recipe_from_techniques
from chiaroscuro.techniques.environment import Environment

W, H = 96, 72
SHADING = ("blinn-phong", "toon")
MATERIAL = ("reflection", "refraction", "environment-lighting")
SHADOWS = ("planar", "map", "volumes", "volumes-zpass", "intervals")
CSG = ("csg-goldfeather", "csg-scs")
POST = ("aa", "edges", "contours")
MEMBERS = SHADING + MATERIAL + ("ao",) + SHADOWS + CSG + POST

#: Pairs refused, each physically meaningless: one choice that two members make differently.
REFUSED = {
    frozenset(SHADING): "a surface has one BRDF: Blinn-Phong and toon both choose the shading model",
    frozenset(CSG): "one CSG object's depth is found by one algorithm: Goldfeather and SCS both choose it",
}

SUN_PATH = SunPath(elevation=40, azimuth=215, light=0)
PROBE_CENTRE, PROBE_RADIUS = np.array([-0.75, 0.7, 0.0]), 0.7
CSG_CENTRE, CSG_HALF, CSG_HOLE = np.array([0.95, 0.5, 0.2]), 0.5, 0.62
REFLECTIVITY, TRANSMISSION, IORS = 0.35, 0.4, (1.45, 1.5, 1.55)
SCENE_AMBIENT = (0.2, 0.2, 0.2)
CAMERA = cs.Camera.look_at((0.2, 2.4, 3.9), (0.1, 0.45, 0.0), fov_y=45.0, near=0.3, far=30.0)
AO_RAYS, AO_SEED = 48, 7
F32 = cs.Recipe(color_format="rgba32float", shadow_map_size=1024)

#: A colour differs when a channel moves by more than this (linear; one 8-bit step near black is 3e-4,
#: at mid-grey 0.008): above float round-off, below every term under test.
CHANGED = 0.004


def sky(d):
    """The test's environment radiance: a smooth sky (blue zenith, pale horizon, brown ground) with a broad
    warm lobe, smooth enough that a 32² cube map and a θ, φ quadrature both resolve it."""
    d = np.asarray(d, np.float64)
    y = d[..., 1:2]
    up = np.clip(y, 0, 1)
    colour = np.where(y >= 0, (1 - up) * np.array([0.8, 0.85, 0.9]) + up * np.array([0.2, 0.35, 0.8]),
                      np.array([0.3, 0.22, 0.15]) + (np.array([0.8, 0.85, 0.9]) - np.array([0.3, 0.22, 0.15])) * np.exp(4 * np.minimum(y, 0)))
    lobe = np.maximum(d @ (np.array([0.5, 0.6, -0.62]) / np.linalg.norm([0.5, 0.6, -0.62])), 0.0)[..., None]
    return colour + np.array([0.9, 0.7, 0.4]) * lobe ** 6


ENVIRONMENT = Environment.from_function(lambda d: sky(d).astype(np.float32), 32, name="test sky")


def csg_object():
    return cs.csg.box(2 * CSG_HALF) - cs.csg.sphere(CSG_HOLE, 32)


# --------------------------------------------------------------------------- realising a set of members


def shadow_assignment(members) -> tuple:
    """The shadow technique of each light (sun, spot) for these members; None where too many for the lights."""
    lights = [None, None]
    if "intervals" in members:
        lights[0] = "intervals"
    for name in SHADOWS:
        if name in members and name != "intervals":
            if None not in lights:
                return None
            lights[lights.index(None)] = name
    return tuple(lights)


def material_of(members, base: dict, **extra) -> cs.Material:
    fields = dict(base)
    if "reflection" in members:
        fields["reflectivity"] = REFLECTIVITY
    if "refraction" in members:
        fields.update(transmission=TRANSMISSION, ior=IORS)
    if "environment-lighting" in members:
        fields["environment_lighting"] = 1.0
    if LAFORTUNE in members:
        fields["brdf"] = ISOTROPIC
    fields.update(extra)
    return cs.Material(**fields)


#: The Lafortune context (issue 11), not a member of the matrix above: the probe sphere and the CSG object wear
#: the isotropic preset (their meshes have no uvs: isotropic lobes need no tangent frame), the ground (uvs: T = +x,
#: B = −z) the anisotropic one, its highlight drawn out along B.
LAFORTUNE = "lafortune"
ISOTROPIC, ANISOTROPIC = cs.Lafortune.preset("isotropic"), cs.Lafortune.preset("anisotropic")
#: The anisotropic ground's diffuse ρd: enough that shadows and ambient occlusion show on it.
LAFORTUNE_GROUND_DIFFUSE = (0.5, 0.5, 0.5)


def lafortune_ground(members) -> cs.Material:
    return cs.Material(diffuse=LAFORTUNE_GROUND_DIFFUSE, brdf=ANISOTROPIC,
                       environment_lighting=1.0 if "environment-lighting" in members else 0.0)


#: The subsurface members (issue 12; section 7), not members of the matrix above: frame-wide wrap lighting (every
#: material's BRDF; "tinted-wrap" is the same slot), a Recipe choice by its -t name like the others.
WRAP = "wrap"
FRAME_WIDE_SUBSURFACE = (WRAP,)

PROBE_BASE = dict(diffuse=(0.7, 0.35, 0.2), specular=(0.35, 0.35, 0.35), shininess=24)
CSG_BASE = dict(diffuse=(0.2, 0.45, 0.8), specular=(0.3, 0.3, 0.3), shininess=24)
GROUND = dict(diffuse=(0.5, 0.5, 0.5))
_SCENES: dict = {}


def build_scene(csg: bool, probe: cs.Material, csg_material: cs.Material, dark_light=None, lights=2, ground=None, tree=None) -> cs.Scene:
    """Ground (0, `ground` or GROUND), probe sphere (1), CSG object (2, optional: `tree` or csg_object()); the sun
    (0, on SUN_PATH at t = 1/2) and a spot light (1); the AO bake (AO_RAYS, AO_SEED) and the ground's occlusion
    intervals made up front."""
    scene = cs.Scene(background=(0.0, 0.0, 0.0), ambient=SCENE_AMBIENT)
    scene.environment = ENVIRONMENT
    scene.add(cs.Mesh.plane((6, 6), (16, 16), name="ground"), material=ground or cs.Material(**GROUND))
    scene.add(cs.Mesh.icosphere(4, PROBE_RADIUS, name="probe"), material=probe, transform=math3d.translate(tuple(PROBE_CENTRE)))
    if csg:
        scene.add(tree or csg_object(), material=csg_material, transform=math3d.translate(tuple(CSG_CENTRE)), name="csg")
    scene.sun_path = SUN_PATH
    sun = cs.DirectionalLight(direction=tuple(float(x) for x in SUN_PATH.direction(0.5)), intensity=0.0 if dark_light == 0 else 0.7)
    spot = cs.SpotLight(position=(1.2, 3.6, -2.0), direction=(-0.5, -1.0, 0.75), intensity=0.0 if dark_light == 1 else 0.6,
                        inner_angle=24.0, outer_angle=34.0)
    for light in (sun, spot)[:lights]:
        scene.add_light(light)
    bake_ambient_occlusion(scene, rays=AO_RAYS, seed=AO_SEED, progress=False)
    bake_intervals(scene, resolution=96, steps=96, receivers=[0], progress=False)
    return scene


def scene_for(members, dark_light=None, **material_extra) -> cs.Scene:
    csg = any(m in members for m in CSG)
    mat = frozenset(m for m in members if m in MATERIAL + (LAFORTUNE,))
    key = (csg, mat, dark_light, tuple(sorted(material_extra.items())))
    if key not in _SCENES:
        _SCENES[key] = build_scene(csg, material_of(mat, PROBE_BASE, **material_extra),
                                   material_of(mat, CSG_BASE, **material_extra), dark_light,
                                   ground=lafortune_ground(mat) if LAFORTUNE in mat else None)
    return _SCENES[key]


def recipe_for(members, lights=None) -> cs.Recipe:
    """The recipe of a set of members; `lights` (a shadow_assignment of a larger set) keeps each shadow
    technique on the light it had there."""
    names = ["toon"] if "toon" in members else []
    names += ["ao"] if "ao" in members else []
    names += [m for m in CSG if m in members]
    names += [{"aa": "aa4", "edges": "edges", "contours": "contours"}[m] for m in POST if m in members]
    names += [m for m in FRAME_WIDE_SUBSURFACE if m in members]
    recipe = recipe_from_techniques(names, F32)
    lights = shadow_assignment(members) if lights is None else tuple(t if t in members else None for t in lights)
    if any(lights):
        recipe = recipe.with_(shadows=lights)
    return recipe


@pytest.fixture(scope="module", autouse=True)
def bake_cache(tmp_path_factory):
    """The AO and interval bakes go to an empty disk cache of this module's own."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("CHIAROSCURO_CACHE", str(tmp_path_factory.mktemp("cache")))
        yield


@pytest.fixture(scope="module")
def renderer():
    return cs.Renderer(W, H)


_FRAMES: dict = {}


def render(renderer, members, lights=None, dark_light=None, **material_extra) -> np.ndarray:
    """H×W×3 linear colour of `members` (cached: many checks share frames)."""
    recipe = recipe_for(members, lights)
    scene = scene_for(members, dark_light, **material_extra)
    key = (id(scene), recipe)
    if key not in _FRAMES:
        _FRAMES[key] = renderer.render(scene, CAMERA, recipe).color[..., :3].copy()
    return _FRAMES[key]


# --------------------------------------------------------------------------- where each member acts (CPU oracles)

_ORACLES: dict = {}


def oracle(csg: bool) -> dict:
    """Per pixel, from embree casts of the scene (the CSG object by its exact Boolean mesh): object index,
    hit points, camera-facing normals, each light's visibility, the one-pixel silhouette band."""
    if csg in _ORACLES:
        return _ORACLES[csg]
    scene = scene_for(CSG[:1] if csg else ())
    meshes = {2: boolean_mesh(scene.objects[2].csg)} if csg else None
    vis = []
    for i in range(2):
        visible, covered, points, normals, ids = visibility_raycast(scene, CAMERA, W, H, i, meshes=meshes)
        vis.append(visible)
    band = rc.silhouette_band(ids, 1)
    to_light = [np.broadcast_to(-np.asarray(scene.lights[0].direction) / np.linalg.norm(scene.lights[0].direction), points.shape)]
    spot = scene.lights[1]
    d = np.asarray(spot.position) - points
    to_light.append(d / np.linalg.norm(d, axis=-1, keepdims=True))
    axis = np.asarray(spot.direction) / np.linalg.norm(spot.direction)
    cone = -np.einsum("...i,i", to_light[1], axis) > math.cos(math.radians(spot.inner_angle))
    facing = [np.einsum("...i,...i", normals, l) > 0.2 for l in to_light]
    reached = [facing[0] & covered, facing[1] & cone & covered]
    _ORACLES[csg] = out = dict(ids=ids, covered=covered, points=points, normals=normals, visible=vis, band=band,
                               reached=reached, scene=scene)
    return out


def accessibility_at(scene, object_index, points, mask):
    """The bake's per-vertex accessibility and bent normal of `object_index`, interpolated (barycentric,
    on the render mesh's triangles found by an embree cast) at the pixels' hit points."""
    obj = scene.objects[object_index]
    bake = bake_ambient_occlusion(scene, rays=AO_RAYS, seed=AO_SEED, progress=False).objects[object_index]
    o, d = rc.camera_rays(CAMERA, W, H)[:2]
    return rc.interpolate_at_hits(obj.mesh.render.positions, obj.mesh.render.indices, obj.transform, o[mask], d[mask],
                                  np.concatenate([np.asarray(bake.accessibility)[:, None], np.asarray(bake.bent_normals)], 1))


def member_regions(member, members, lights) -> dict:
    """{region name: H×W bool}: where `member` must change the frame of `members` (outside silhouette bands);
    each region is checked on its own, so a term dropped on the CSG object alone shows."""
    csg = any(m in members for m in CSG)
    o = oracle(csg)
    inner = o["covered"] & ~o["band"]
    regions = {}
    if member in SHADING or member in (LAFORTUNE, WRAP):
        regions["lit pixels"] = inner & (o["reached"][0] | o["reached"][1]) & (o["ids"] != 2)
    elif member in MATERIAL:
        regions["probe"] = inner & (o["ids"] == 1)
    elif member in CSG:
        regions["csg object"] = o["ids"] == 2
    elif member == "ao":
        scene = scene_for(members)
        ground = inner & (o["ids"] == 0)
        a = np.ones((H, W))
        a[ground] = accessibility_at(scene, 0, o["points"], ground)[:, 0]
        regions["occluded ground"] = ground & (a < 0.75)
        if csg:  # the bake's A of a CSG object is its primitives' own; the oracle's is the exact solid's
            regions["csg object"] = occluded_csg_pixels()
    elif member in SHADOWS:
        i = lights.index(member)
        shadowed = ~o["visible"][i] & o["reached"][i]
        shadowed &= ~boundary_band(o["visible"][i] | ~o["covered"], 2) & ~o["band"]
        if member in ("planar", "intervals"):  # receivers only: the ground
            shadowed &= o["ids"] == 0
        regions[f"light {i}'s shadow"] = shadowed
    else:  # AA, Sobel edges, contours act at silhouettes
        regions["silhouettes"] = o["band"] & ~rc.silhouette_band(o["ids"] == 2, 1)
    if csg and member in SHADING + MATERIAL + (LAFORTUNE, WRAP):
        regions["csg object"] = inner & (o["ids"] == 2) & ((o["reached"][0] | o["reached"][1]) if member in SHADING + (LAFORTUNE, WRAP) else True)
    if csg and member in POST:
        regions["csg object's silhouette"] = rc.silhouette_band(o["ids"] == 2, 1)
    return regions


def occluded_csg_pixels():
    """CSG pixels (away from every silhouette) whose accessibility, by the oracle's own 256 cosine rays per
    pixel against the exact Boolean, is below 0.6: the hollow's inside and the sides near the ground."""
    if "occluded csg" not in _ORACLES:
        o = oracle(True)
        mask = csg_hits()[0]
        a = np.ones((H, W))
        a[mask] = accessibility_raycast(o["scene"], o["points"][mask], o["normals"][mask], rays=256, seed=AO_SEED,
                                        meshes={2: boolean_mesh(o["scene"].objects[2].csg)})
        _ORACLES["occluded csg"] = mask & (a < 0.6)
    return _ORACLES["occluded csg"]


#: (fraction of the member's pixels that must change by more than CHANGED) per member.
EFFECT = {**{m: 0.9 for m in MEMBERS + (LAFORTUNE, WRAP)}, "aa": 0.25, "edges": 0.15, "contours": 0.25, "ao": 0.8}
#: Members that paint lines over the image: a pixel they made black cannot show another member's change.
DARKENING = ("edges", "contours")


def member_effect(renderer, member, members) -> dict:
    """{region: (fraction of its pixels changed when `member` joins the others, pixel count)}."""
    lights = shadow_assignment(members)
    rest = tuple(m for m in members if m != member)
    if member in SHADING:  # the other value of the same choice
        rest = rest + (SHADING[1 - SHADING.index(member)],)
    with_member = render(renderer, members, lights)
    without = render(renderer, rest, lights)
    changed = np.abs(with_member - without).max(-1) > CHANGED
    painted = np.zeros((H, W), bool)
    if any(m in members for m in DARKENING):
        painted = (with_member.max(-1) < CHANGED) & (without.max(-1) < CHANGED)
    out = {}
    for name, where in member_regions(member, members, lights).items():
        if (where & ~painted).sum() < 15 <= where.sum():
            continue  # the lines of another member cover the region: nothing can show through them
        where = where & ~painted
        out[name] = (float(changed[where].mean()) if where.any() else 0.0, int(where.sum()))
    return out


#: (member, region) -> why it is dropped today: checked strictly (a gap that closes fails until it is removed here).
KNOWN_GAPS: dict = {}


def check_set(renderer, members):
    report, failures = [], []
    for member in members:
        for region, (fraction, n) in member_effect(renderer, member, members).items():
            report.append(f"{member} on {region} {100 * fraction:.0f}% of {n}")
            dropped = n < 15 or fraction < EFFECT[member]
            if (member, region) in KNOWN_GAPS:
                if not dropped:
                    failures.append(f"{member} on the {region} now works ({100 * fraction:.1f}% of {n} px): remove it from KNOWN_GAPS")
            elif dropped:
                failures.append(f"{member} on the {region}: {100 * fraction:.1f}% of {n} px changed (need {100 * EFFECT[member]:.0f}%)")
    print(" + ".join(members) + ": " + ", ".join(report))
    return failures


# --------------------------------------------------------------------------- 1. pairs and triples

PAIRS = [p for p in itertools.combinations(MEMBERS, 2) if frozenset(p) not in REFUSED]


@pytest.mark.parametrize("pair", PAIRS, ids=["+".join(p) for p in PAIRS])
def test_pair_renders_every_term(renderer, pair):
    failures = check_set(renderer, pair)
    assert not failures, f"{' + '.join(pair)}: a term is silently dropped: " + "; ".join(failures)


def _triples(count=30, seed=9):
    """A stratified sample (fixed seed): each next triple is drawn among those whose members have been used
    least, so every member appears in 5 or 6 of the 30."""
    rng = random.Random(seed)
    allowed = [t for t in itertools.combinations(MEMBERS, 3)
               if not any(frozenset(p) in REFUSED for p in itertools.combinations(t, 2)) and shadow_assignment(t) is not None]
    chosen, uses = [], {m: 0 for m in MEMBERS}
    while len(chosen) < count:
        score = {t: sum(uses[m] for m in t) for t in allowed if t not in chosen}
        t = rng.choice([t for t, v in score.items() if v == min(score.values())])
        chosen.append(t)
        for m in t:
            uses[m] += 1
    return chosen


TRIPLES = _triples()


@pytest.mark.parametrize("triple", TRIPLES, ids=["+".join(t) for t in TRIPLES])
def test_triple_renders_every_term(renderer, triple):
    failures = check_set(renderer, triple)
    assert not failures, f"{' + '.join(triple)}: a term is silently dropped: " + "; ".join(failures)


# --------------------------------------------------------------------------- 2. exact compositions (frame against frame)


def test_ao_change_is_the_same_under_toon_and_blinn_phong(renderer):
    """AO scales the ambient term only: frame(S + ao) − frame(S) = (A − 1)·ambient ⊙ scene ambient, whatever the BRDF."""
    where = oracle(False)["covered"]
    delta = {s: render(renderer, (s, "ao")) - render(renderer, (s,)) for s in SHADING}
    err = np.abs(delta["toon"] - delta["blinn-phong"]).max(-1)[where]
    size = np.abs(delta["blinn-phong"]).max(-1)[where]
    print(f"AO's change: up to {size.max():.4f}; toon − Blinn-Phong: max {err.max():.2e} over {where.sum()} px")
    assert size.max() > 0.05 and err.max() < 1e-4


def test_reflection_adds_r_times_env_minus_local_whatever_the_brdf(renderer):
    """colour = (1 − r)·local + r·env(R): frame(S + reflection) − (1 − r)·frame(S) is r·env(R), the same for every BRDF."""
    o = oracle(False)
    probe = o["covered"] & (o["ids"] == 1) & ~o["band"]
    seen = {s: render(renderer, (s, "reflection")) - (1 - REFLECTIVITY) * render(renderer, (s,)) for s in SHADING}
    err = np.abs(seen["toon"] - seen["blinn-phong"]).max(-1)[probe]
    local_gap = np.abs(render(renderer, ("toon",)) - render(renderer, ("blinn-phong",))).max(-1)[probe]
    print(f"r·env(R) from toon vs Blinn-Phong frames: max {err.max():.2e} over {probe.sum()} px (the local terms differ by up to {local_gap.max():.3f})")
    assert local_gap.max() > 0.05 and err.max() < 1e-4


SHADOW_CONTEXTS = (("blinn-phong",), ("toon",), ("reflection", "environment-lighting"), ("toon", "refraction", "ao"))
#: Pixels of the shadow (resp. lit region) that must match the light-off (resp. unshadowed) frame within
#: SHADOW_TOLERANCE; occlusion intervals are a box-filtered penumbra over a 96² bake, so their edges are soft.
SHADOW_AGREE = {"planar": 0.99, "map": 0.99, "volumes": 0.99, "volumes-zpass": 0.99, "intervals": 0.95}
#: Lit pixels left alone: the shadow map darkens 1.75 % of them (50 px, all on the probe sphere where the sun
#: grazes it, N·L 0.25–0.55, by up to 0.036: its PCF and slope bias at grazing light), measured here.
LIT_AGREE = {**SHADOW_AGREE, "map": 0.98}
SHADOW_TOLERANCE = 2e-3


@pytest.mark.parametrize("technique", SHADOWS)
def test_shadow_removes_exactly_its_lights_term(renderer, technique):
    """Against the CPU shadow oracle (embree): where the light is blocked the frame is the frame with that light
    switched off, where it is not the frame is the unshadowed one, under either BRDF and with environment terms."""
    shadow_composes(renderer, technique, SHADOW_CONTEXTS)


def shadow_composes(renderer, technique, contexts, light_term_at_least=0.03):
    """Under each context: the shadowed pixels are the light-off frame's, the lit ones the unshadowed frame's."""
    o = oracle(False)
    for context in contexts:
        members = context + (technique,)
        lights = shadow_assignment(members)
        i = lights.index(technique)
        shadowed = next(iter(member_regions(technique, members, lights).values()))
        lit = o["visible"][i] & o["covered"] & ~o["band"] & ~boundary_band(o["visible"][i] | ~o["covered"], 2)
        if technique in ("planar", "intervals"):
            lit &= o["ids"] == 0
        frame = render(renderer, members, lights)
        dark = render(renderer, context, lights, dark_light=i)
        plain = render(renderer, context, lights)
        in_shadow = np.abs(frame - dark).max(-1)[shadowed]
        in_light = np.abs(frame - plain).max(-1)[lit]
        light_term = np.abs(plain - dark).max(-1)[shadowed]
        good_shadow, good_lit = np.mean(in_shadow < SHADOW_TOLERANCE), np.mean(in_light < SHADOW_TOLERANCE)
        print(f"{technique} on light {i} + {'+'.join(context)}: shadow {shadowed.sum()} px, {100 * good_shadow:.2f}% = light-off frame "
              f"(median |Δ| {np.median(in_shadow):.1e}, the light's term median {np.median(light_term):.3f}); "
              f"lit {lit.sum()} px, {100 * good_lit:.2f}% unchanged")
        assert shadowed.sum() > 100 and np.median(light_term) > light_term_at_least
        assert good_shadow >= SHADOW_AGREE[technique] and good_lit >= LIT_AGREE[technique]


# --------------------------------------------------------------------------- 3. oracle compositions (frame against numpy)

EYE = np.linalg.inv(np.asarray(CAMERA.view, np.float64))[:3, 3]


def _reflect(d, n):
    return d - 2 * np.sum(d * n, -1, keepdims=True) * n


def _refract(d, n, eta):
    """numpy refract(I, N, η) (the GLSL/WGSL definition); the mirror direction on total internal reflection."""
    c = np.sum(d * n, -1, keepdims=True)
    k = 1.0 - eta * eta * (1.0 - c * c)
    t = eta * d - (eta * c + np.sqrt(np.maximum(k, 0))) * n
    return np.where(k < 0, _reflect(d, n), t)


def _schlick(ior, cos_theta):
    f0 = ((ior - 1.0) / (ior + 1.0)) ** 2
    return f0 + (1.0 - f0) * (1.0 - np.clip(cos_theta, 0.0, 1.0)) ** 5


def irradiance_quadrature(normals, steps=90):
    """(1/π)∫ sky(ω) max(0, n·ω) dω by a θ, φ midpoint rule (the renderer's irradiance map is not used)."""
    th = (np.arange(steps) + 0.5) / steps * np.pi
    ph = (np.arange(2 * steps) + 0.5) / (2 * steps) * 2 * np.pi
    T, P = np.meshgrid(th, ph, indexing="ij")
    weight = (np.sin(T) * (np.pi / steps) ** 2).reshape(-1)
    omega = np.stack([np.sin(T) * np.cos(P), np.cos(T), np.sin(T) * np.sin(P)], -1).reshape(-1, 3)
    radiance = sky(omega) * weight[:, None]
    return np.maximum(np.asarray(normals) @ omega.T, 0.0) @ radiance / np.pi


def probe_hits(min_cos=0.3):
    """(mask, view directions, points, analytic normals) of the probe sphere's pixels, away from its rim."""
    o = oracle(False)
    origins, dirs = rc.camera_rays(CAMERA, W, H)[:2]
    t = rc.ray_sphere(origins, dirs, PROBE_CENTRE, PROBE_RADIUS)
    hit = np.isfinite(t)
    points = origins + np.where(hit, t, 0)[..., None] * dirs
    normals = (points - PROBE_CENTRE) / PROBE_RADIUS
    mask = hit & (o["ids"] == 1) & ~o["band"] & (-np.sum(dirs * normals, -1) > min_cos)
    return mask, dirs, points, normals


def toon_near_threshold(points, normals, material, lights, bands):
    """Pixels where a normal off by ~1° could change the toon ramp's band or the highlight: N·L·B within 0.03
    of a whole number (N·L > 0), or (N·H)^shininess within 0.05 of the highlight threshold."""
    near = np.zeros(len(points), bool)
    v = EYE - points
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    for light in lights:
        to_light, _ = ref_shading.light_sample(light, points)
        n_dot_l = np.sum(normals * to_light, -1)
        x = n_dot_l * bands
        near |= (n_dot_l > -0.01) & (np.abs(x - np.round(x)) < 0.03)
        h = to_light + v
        h /= np.linalg.norm(h, axis=-1, keepdims=True)
        spec = np.maximum(np.sum(normals * h, -1), 0) ** material.shininess
        near |= (n_dot_l > 0) & (np.abs(spec - cs.Toon().highlight) < 0.05)
    return near


def _report(what, got, want, tolerance):
    err = np.abs(got - want).max(-1)
    print(f"{what}: {len(err)} px, |GPU − numpy| median {np.median(err):.4f}, p99 {np.quantile(err, 0.99):.4f}, max {err.max():.4f} "
          f"(colour up to {want.max():.3f}); {100 * np.mean(err < tolerance):.2f}% within {tolerance}")
    return err


def test_ao_with_environment_lighting_is_albedo_a_e_of_b(renderer):
    """colour = Σ direct (Blinn-Phong, numpy) + A·ambient ⊙ scene ambient + albedo·A·E(B): A and B the embree
    bake's, interpolated at the hit points, E(B) by quadrature of the sky function about the bent normal."""
    members = ("ao", "environment-lighting")
    extra = dict(specular=(0.0, 0.0, 0.0))
    frame = render(renderer, members, **extra)
    scene = scene_for(members, **extra)
    mask, dirs, points, normals = probe_hits()
    probe = scene.objects[1].material
    ab = accessibility_at(scene, 1, points, mask)
    a, bent = ab[:, :1], ab[:, 1:] / np.linalg.norm(ab[:, 1:], axis=1, keepdims=True)
    direct = ref_shading.blinn_phong(points[mask], normals[mask], EYE, probe, scene.lights, (0.0, 0.0, 0.0))
    albedo = np.asarray(probe.diffuse)
    want = direct + a * np.asarray(probe.ambient) * np.asarray(SCENE_AMBIENT) + albedo * a * irradiance_quadrature(bent)
    tolerance = 0.02
    err = _report("AO + environment lighting", frame[mask], want, tolerance)
    without_ao = direct + np.asarray(probe.ambient) * np.asarray(SCENE_AMBIENT) + albedo * irradiance_quadrature(normals[mask])
    gap = np.abs(without_ao - want).max(-1)
    print(f"  (the same without A and B: off by up to {gap.max():.3f}, median {np.median(gap):.4f}; A from {a.min():.2f} to {a.max():.2f})")
    assert mask.sum() > 300 and np.quantile(gap, 0.9) > 2 * tolerance
    assert np.mean(err < tolerance) >= 0.99


def test_toon_with_reflection_is_keep_toon_plus_r_env(renderer):
    """colour = (1 − r)·toon(documented ramp formula, numpy) + r·sky(reflect(I, N)), sky evaluated in numpy."""
    frame = render(renderer, ("toon", "reflection"))
    scene = scene_for(("reflection",))
    mask, dirs, points, normals = probe_hits()
    toon, _ = ref_shading.toon(points[mask], normals[mask], EYE, scene.objects[1].material, scene.lights, SCENE_AMBIENT,
                               bands=cs.Recipe().toon_bands, highlight=cs.Toon().highlight)
    near = toon_near_threshold(points[mask], normals[mask], scene.objects[1].material, scene.lights, cs.Recipe().toon_bands)
    want = (1 - REFLECTIVITY) * toon + REFLECTIVITY * sky(_reflect(dirs[mask], normals[mask]))
    tolerance = 0.02
    err = _report("toon + reflection", frame[mask][~near], want[~near], tolerance)
    assert (~near).sum() > 300 and np.mean(err < tolerance) >= 0.99


def test_fresnel_weights_refraction_with_dispersion(renderer):
    """Schlick per channel (F0 from each ior): colour_c = t·F_c·sky(R)_c + t·(1 − F_c)·sky(refract(I, N, 1/ior_c))_c
    (no local term: diffuse and specular 0)."""
    extra = dict(diffuse=(0.0, 0.0, 0.0), specular=(0.0, 0.0, 0.0), fresnel=True)
    frame = render(renderer, ("refraction",), **extra)
    mask, dirs, points, normals = probe_hits(min_cos=0.15)
    d, n = dirs[mask], normals[mask]
    iors = np.asarray(IORS)
    f = _schlick(iors[None, :], np.sum(-d * n, -1, keepdims=True))
    refracted = np.stack([sky(_refract(d, n, 1 / iors[c]))[:, c] for c in range(3)], -1)
    want = TRANSMISSION * (f * sky(_reflect(d, n)) + (1 - f) * refracted)
    tolerance = 0.005
    err = _report("Fresnel + refraction (dispersion)", frame[mask], want, tolerance)
    plain = TRANSMISSION * refracted  # what the frame would be without Fresnel
    gap = np.abs(plain - want).max(-1)
    print(f"  (without Fresnel: {100 * np.mean(gap > tolerance):.0f}% of the pixels off by more than {tolerance}, up to {gap.max():.3f}; "
          f"F from {f.min():.3f} to {f.max():.3f})")
    assert gap.max() > 5 * tolerance and np.mean(gap > tolerance) > 0.25
    assert np.mean(err < tolerance) >= 0.99


def csg_hits():
    """(mask, view directions, points, normals) of the CSG object's pixels by the exact Boolean (embree), away
    from every primitive's silhouette; normals analytic on the spherical hollow, the box's faces elsewhere."""
    from chiaroscuro.reference.csg import primitive_band

    o = oracle(True)
    origins, dirs = rc.camera_rays(CAMERA, W, H)[:2]
    target = EYE - np.asarray(CAMERA.view, np.float64)[2, :3]  # the view matrix's third row: the camera's back axis
    band = primitive_band(scene_for(CSG[:1]).objects[2].csg, EYE, target, CAMERA.fov_y, W, H, world=math3d.translate(tuple(CSG_CENTRE)))
    mask = (o["ids"] == 2) & ~o["band"] & ~band
    points, normals = o["points"].copy(), o["normals"].copy()
    radial = points - CSG_CENTRE
    inside_box = np.all(np.abs(radial) < CSG_HALF - 1e-3, axis=-1)  # not on a face of the box
    on_hollow = inside_box & (np.abs(np.linalg.norm(radial, axis=-1) - CSG_HOLE) < 0.03)
    normals[on_hollow] = -radial[on_hollow] / np.linalg.norm(radial[on_hollow], axis=-1, keepdims=True)
    return mask, dirs, points, normals


def test_csg_blinn_phong_control(renderer):
    """The CSG oracle's hit points and normals reproduce today's CSG shading (Blinn-Phong), so the two tests
    below measure the combination, not the oracle."""
    frame = render(renderer, ("csg-goldfeather",))
    scene = scene_for(CSG[:1])
    mask, dirs, points, normals = csg_hits()
    want = ref_shading.blinn_phong(points[mask], normals[mask], EYE, scene.objects[2].material, scene.lights, SCENE_AMBIENT)
    tolerance = 0.02
    err = _report("CSG, Blinn-Phong", frame[mask], want, tolerance)
    assert mask.sum() > 200 and np.mean(err < tolerance) >= 0.98


def test_csg_with_toon(renderer):
    """CSG pixels shaded like every other surface: the documented toon formula at the exact Boolean's hit points."""
    frame = render(renderer, ("toon", "csg-goldfeather"))
    scene = scene_for(CSG[:1])
    mask, dirs, points, normals = csg_hits()
    toon, _ = ref_shading.toon(points[mask], normals[mask], EYE, scene.objects[2].material, scene.lights, SCENE_AMBIENT,
                               bands=cs.Recipe().toon_bands, highlight=cs.Toon().highlight)
    near = toon_near_threshold(points[mask], normals[mask], scene.objects[2].material, scene.lights, cs.Recipe().toon_bands)
    tolerance = 0.02
    err = _report("CSG × toon", frame[mask][~near], toon[~near], tolerance)
    assert (~near).sum() > 200 and np.mean(err < tolerance) >= 0.98


def test_csg_with_reflection(renderer):
    """CSG pixels get the environment slot too: (1 − r)·Blinn-Phong + r·sky(R) at the exact Boolean's hit points."""
    frame = render(renderer, ("reflection", "csg-scs"))
    scene = scene_for(("reflection",) + CSG[:1])
    mask, dirs, points, normals = csg_hits()
    local = ref_shading.blinn_phong(points[mask], normals[mask], EYE, scene.objects[2].material, scene.lights, SCENE_AMBIENT)
    want = (1 - REFLECTIVITY) * local + REFLECTIVITY * sky(_reflect(dirs[mask], normals[mask]))
    tolerance = 0.02
    err = _report("CSG × reflection", frame[mask], want, tolerance)
    assert mask.sum() > 200 and np.mean(err < tolerance) >= 0.98


# --------------------------------------------------------------------------- 4. what stays refused, and why

#: Each refused combination: (how a user asks for it, the sentence's key words, why it is meaningless).
REFUSALS = [
    (["blinn-phong", "toon"], "both choose the shading model", REFUSED[frozenset(SHADING)]),
    (["csg-goldfeather", "csg-scs"], "both choose the CSG algorithm", REFUSED[frozenset(CSG)]),
    (["shadow-map", "volumes"], "both choose the shadow technique",
     "one light's visibility is found once: two techniques for every light would be two answers for one "
     "light (a tuple gives each light its own, shadows=('map', 'volumes'))"),
]


@pytest.mark.parametrize("names, sentence, why", REFUSALS, ids=["+".join(r[0]) for r in REFUSALS])
def test_refused_with_a_sentence(names, sentence, why, tmp_path, capsys):
    from chiaroscuro.cli import main

    with pytest.raises(InputError, match=sentence):
        recipe_from_techniques(names)
    out = tmp_path / "out.png"
    argv = ["render", "demo", "--size", "32x24", "-o", str(out)] + [a for n in names for a in ("-t", n)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert sentence in err and "Traceback" not in err and not out.exists()


def test_intervals_only_for_the_sun(renderer):
    """Occlusion intervals are baked along the sun's path: they cannot shadow another light (the spot light),
    which has no path to bake; the sentence says which light to give another technique."""
    scene = scene_for(())
    with pytest.raises(InputError, match="occlusion intervals shadow only the sun path's light 0"):
        renderer.render(scene, CAMERA, F32.with_(shadows=("map", "intervals")))
    with pytest.raises(InputError, match="occlusion intervals shadow only the sun path's light 0"):
        renderer.render(scene, CAMERA, F32.with_(shadows="intervals"))


# --------------------------------------------------------------------------- 5. surface detail (issue 10)
# Every surface choice × every BRDF, ambient, environment and visibility choice, on the ground plane (the scene's
# object with uvs: u = x/6 + 1/2, v = 1/2 − z/6, T = +x, B = −z, N = +y), each against numpy with the normal the
# map *describes* (computed from the analytic functions the maps are sampled from, never from the GPU): the
# colour of the row's oracle composition above with that normal.  Plus CSG primitives with a normal map.

GROUND_SIZE = 6.0
#: The ground of the surface rows: specular, so the highlight moves with the normal too.
SURFACE_GROUND = dict(diffuse=(0.55, 0.5, 0.45), specular=(0.3, 0.3, 0.3), shininess=24)
#: Material changes per row (environment rows: the environment slot on the mapped ground).
SURFACE_CONTEXTS = {
    "blinn-phong": {}, "toon": {}, "ao": {},
    "reflection": dict(reflectivity=REFLECTIVITY), "refraction": dict(transmission=TRANSMISSION, ior=1.5),
    "environment-lighting": dict(environment_lighting=1.0, specular=(0.0, 0.0, 0.0)),
    "planar": {}, "volumes": {}, "map": {},
    # The ground's own tinted wrap lighting (issue 12): the wrapped diffuse and the tint follow the mapped normal.
    WRAP: dict(brdf=cs.Wrap(wrap=0.3, scatter_color=(0.15, 0.0, 0.0))),
}
SURFACES = ("normal-map", "bump-map", "parallax", "distance-map")
#: Slopes of the normal map: n_t ∝ (a·cos 2π·2u, a·sin 2π·3v, 1) (tilts up to 32°), 64² texels; glTF scale 0.8.
NORMAL_SLOPE, NORMAL_TEXELS, NORMAL_SCALE = 0.62, 64, 0.8
#: Height fields: h = 1/2 + 0.3·sin 2π·2u·cos 2π·3v (smooth: 32+ texels a period at 128²).
HEIGHT_TEXELS = 128
BUMP_SCALE = 0.6  # the world height of h = 1: slopes up to 0.6·0.3·2π·3.6/6 ≈ 0.7
CARVE_DEPTH = 0.4  # parallax and distance map: h = 0 lies 0.4 m below the ground
#: (fraction of the ground's pixels that must be within tolerance, tolerance) per surface: the carved surfaces
#: are found by a search (POM's linear steps + refinement, sphere tracing), the maps are looked up.
SURFACE_AGREE = {"normal-map": (0.99, 0.02), "bump-map": (0.99, 0.02), "parallax": (0.95, 0.03), "distance-map": (0.95, 0.03)}


def texel_uvs(size):
    """(u, v) of a size² texture's texel centres, row 0 = v near 1 (Material maps are images: top row first)."""
    c = (np.arange(size) + 0.5) / size
    return np.meshgrid(c, 1.0 - c)


def normal_map_normal(u, v):
    """The tangent-space unit normal the test's normal map stores at (u, v) (before normal_scale)."""
    n = np.stack([NORMAL_SLOPE * np.cos(4 * np.pi * u), NORMAL_SLOPE * np.sin(6 * np.pi * v), np.ones_like(u)], -1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def height_field(u, v):
    """(h, ∂h/∂u, ∂h/∂v) of the test's height field."""
    su, cu, sv, cv = np.sin(4 * np.pi * u), np.cos(4 * np.pi * u), np.sin(6 * np.pi * v), np.cos(6 * np.pi * v)
    return 0.5 + 0.3 * su * cv, 0.3 * 4 * np.pi * cu * cv, -0.3 * 6 * np.pi * su * sv


NORMAL_MAP = ((normal_map_normal(*texel_uvs(NORMAL_TEXELS)) + 1.0) / 2.0).astype(np.float32)
HEIGHT = height_field(*texel_uvs(HEIGHT_TEXELS))[0].astype(np.float32)


def surface_choice(surface) -> dict:
    """The ground's Material fields for a surface choice."""
    if surface == "normal-map":
        return dict(normal_map=NORMAL_MAP, normal_scale=NORMAL_SCALE)
    if surface == "bump-map":
        return dict(surface=cs.BumpMap(HEIGHT, BUMP_SCALE))
    if surface == "parallax":
        return dict(surface=cs.Parallax(HEIGHT, CARVE_DEPTH, occlusion=True, min_steps=32, max_steps=64))
    return dict(surface=cs.DistanceMapped(HEIGHT, CARVE_DEPTH, iterations=32, slices=32))


def ground_hits(carve: float = 0.0, height=None):
    """(mask, view directions, hit points, uvs) of the ground's pixels by analytic casts at the plane y = 0
    — or, `carve` > 0, at the surface carved into it, y = −carve·(1 − h(u, v)) (a 512-step march then 30
    bisections, `height` the analytic h) — away from every silhouette; mask: the embree oracle's ground."""
    o = oracle(False)
    origins, dirs = rc.camera_rays(CAMERA, W, H)[:2]
    t = np.where(dirs[..., 1] < 0, -origins[..., 1] / np.minimum(dirs[..., 1], -1e-12), np.inf)
    mask = (o["ids"] == 0) & ~o["band"] & np.isfinite(t)
    t = np.where(mask, t, 0.0)
    if carve > 0:
        def below(s):  # the ray point at s is inside the carved solid
            p = origins + s[..., None] * dirs
            return p[..., 1] <= -carve * (1.0 - height(p[..., 0] / GROUND_SIZE + 0.5, 0.5 - p[..., 2] / GROUND_SIZE)[0])

        span = carve / np.maximum(-dirs[..., 1], 1e-6)
        lo, found = t.copy(), np.zeros(t.shape, bool)
        hi = t + span
        for k in range(1, 513):
            s = t + span * k / 512
            hit_now = below(s) & ~found
            hi = np.where(hit_now, s, hi)
            lo = np.where(hit_now, t + span * (k - 1) / 512, lo)
            found |= hit_now
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            inside = below(mid)
            hi, lo = np.where(inside, mid, hi), np.where(inside, lo, mid)
        t = hi
    points = origins + t[..., None] * dirs
    uv = np.stack([points[..., 0] / GROUND_SIZE + 0.5, 0.5 - points[..., 2] / GROUND_SIZE], -1)
    mask &= np.all((uv > 0) & (uv < 1), axis=-1)
    return mask, dirs, points, uv


GROUND_FRAME = (np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))  # T, B, N


def from_tangent(n_t, frame):
    t, b, n = frame
    world = n_t[..., :1] * t + n_t[..., 1:2] * b + n_t[..., 2:3] * n
    return world / np.linalg.norm(world, axis=-1, keepdims=True)


def mapped_normal(uv, frame=GROUND_FRAME):
    """The normal map's world normal: its tangent-space x, y × normal_scale (glTF), through T, B, N."""
    n_t = normal_map_normal(uv[..., 0], uv[..., 1]) * np.array([NORMAL_SCALE, NORMAL_SCALE, 1.0])
    return from_tangent(n_t, frame)


def height_normal(uv, height_of_one, uv_scale=(GROUND_SIZE, GROUND_SIZE), frame=GROUND_FRAME):
    """The normal of P + height_of_one·h(u, v)·N (the same slope for the carved surfaces, h = 1 on the mesh):
    N − height_of_one·(∂h/∂u·T/|∂P/∂u| + ∂h/∂v·B/|∂P/∂v|)."""
    _, hu, hv = height_field(uv[..., 0], uv[..., 1])
    n_t = np.stack([-height_of_one * hu / uv_scale[0], -height_of_one * hv / uv_scale[1], np.ones_like(hu)], -1)
    return from_tangent(n_t, frame)


def detail_hits(surface):
    """(mask, view directions, shaded points, the normal the surface choice describes there, the plain normal's
    points and uvs where the ray meets the mesh): the oracle's per-pixel answer for the ground."""
    mesh_hit = ground_hits()
    if surface == "normal-map":
        return mesh_hit[:3] + (mapped_normal(mesh_hit[3]),)
    if surface == "bump-map":
        return mesh_hit[:3] + (height_normal(mesh_hit[3], BUMP_SCALE),)
    mask, dirs, points, uv = ground_hits(CARVE_DEPTH, height_field)
    return mask & mesh_hit[0], dirs, points, height_normal(uv, CARVE_DEPTH)


def surface_render(renderer, surface, context):
    """H×W×3 colour of the ground with `surface` in the scene of the matrix, under `context`'s choice."""
    members = (context,) if context in ("toon", "ao") + SHADOWS else ()
    recipe = recipe_for(members)
    key = ("surface", surface, context)
    if key not in _SCENES:
        _SCENES[key] = build_scene(False, cs.Material(**PROBE_BASE), cs.Material(**CSG_BASE),
                                   ground=cs.Material(**{**SURFACE_GROUND, **SURFACE_CONTEXTS[context], **surface_choice(surface)}))
    scene = _SCENES[key]
    return scene, renderer.render(scene, CAMERA, recipe).color[..., :3].copy()


def surface_oracle(scene, context, mask, dirs, points, normals, shadow_edge=2):
    """(the expected colour of the ground's pixels in `mask` under `context`, pixels to leave out: `shadow_edge`
    px about the sun's shadow edges): the row's composition with these normals."""
    p, n, d = points[mask], normals[mask], dirs[mask]
    ground = scene.objects[0].material
    lights = scene.lights
    skip = np.zeros(len(p), bool)
    if context == "toon":
        want, _ = ref_shading.toon(p, n, EYE, ground, lights, SCENE_AMBIENT, bands=cs.Recipe().toon_bands, highlight=cs.Toon().highlight)
        return want, toon_near_threshold(p, n, ground, lights, cs.Recipe().toon_bands)
    if context == WRAP:
        return subsurface_reference.wrap_shading(p, n, EYE, ground, lights, SCENE_AMBIENT, ground.brdf), skip
    local = ref_shading.blinn_phong(p, n, EYE, ground, lights, SCENE_AMBIENT)
    if context == "ao":  # A scales the ambient term only; the bake's A at the hit points
        a = accessibility_at(scene, 0, points, mask)[:, :1]
        return local + (a - 1.0) * np.asarray(ground.ambient) * np.asarray(SCENE_AMBIENT), skip
    if context == "reflection":
        return (1 - REFLECTIVITY) * local + REFLECTIVITY * sky(_reflect(d, n)), skip
    if context == "refraction":
        return (1 - TRANSMISSION) * local + TRANSMISSION * sky(_refract(d, n, 1 / 1.5)), skip
    if context == "environment-lighting":  # the constant ambient slot's bent normal is the shading normal
        return local + np.asarray(ground.diffuse) * irradiance_quadrature(n, steps=48), skip
    if context in SHADOWS:  # the sun (light 0) blocked by the probe where the embree oracle says so
        visible = oracle(False)["visible"][0]
        unlit = ref_shading.blinn_phong(p, n, EYE, ground, lights[1:], SCENE_AMBIENT)
        edge = boundary_band(visible | ~oracle(False)["covered"], shadow_edge)
        return np.where(visible[mask][:, None], local, unlit), edge[mask]
    return local, skip


SURFACE_ROWS = [(s, c) for s in SURFACES for c in SURFACE_CONTEXTS]


@pytest.mark.parametrize("surface, context", SURFACE_ROWS, ids=[f"{s}+{c}" for s, c in SURFACE_ROWS])
def test_surface_detail_composes(renderer, surface, context):
    """The ground's colour with the surface choice under the context's BRDF / ambient / environment / shadow choice
    is the row's oracle composition at the normal the map describes; without it (the plain normal) it is not."""
    scene, frame = surface_render(renderer, surface, context)
    mask, dirs, points, normals = detail_hits(surface)
    # Carved surfaces are shadowed at the carved point, the embree oracle's visibility is the mesh's: 4 px off its edges.
    edge = 4 if surface in ("parallax", "distance-map") else 2
    want, skip = surface_oracle(scene, context, mask, dirs, points, normals, edge)
    _, _, plain_points, plain_uv = ground_hits()
    flat = np.broadcast_to(GROUND_FRAME[2], plain_points.shape)
    unmapped, _ = surface_oracle(scene, context, mask, dirs, plain_points, flat, edge)
    agree, tolerance = SURFACE_AGREE[surface]
    err = _report(f"{surface} × {context}", frame[mask][~skip], want[~skip], tolerance)
    gap = np.abs(unmapped - want).max(-1)[~skip]
    print(f"  (with the plain normal: {100 * np.mean(gap > tolerance):.0f}% of the pixels off by more than {tolerance}, up to {gap.max():.3f})")
    assert (~skip).sum() > 800 and np.mean(gap > tolerance) > 0.3
    if surface in ("parallax", "distance-map"):  # and the carved surface is not its slope at the mesh's point (no parallax)
        unshifted, _ = surface_oracle(scene, context, mask, dirs, plain_points, height_normal(plain_uv, CARVE_DEPTH), edge)
        shift_gap = np.abs(unshifted - want).max(-1)[~skip]
        print(f"  (without the parallax shift: {100 * np.mean(shift_gap > tolerance):.0f}% of the pixels off by more than {tolerance})")
        assert np.mean(shift_gap > tolerance) > 0.3
    if context != "blinn-phong":  # the context's own term shows on enough pixels for a dropped one to fail the row
        bare, _ = surface_oracle(scene, "blinn-phong", mask, dirs, points, normals)
        term = (np.abs(bare - want).max(-1) > tolerance)[~skip]
        print(f"  ({context}'s term: {term.sum()} px moved by more than {tolerance})")
        assert term.sum() >= 50
    assert np.mean(err < tolerance) >= agree


#: Mesh.box's sides: (outward normal, tangent = +u); B = N × T (scene/mesh.py).
BOX_SIDES = (((1, 0, 0), (0, 0, -1)), ((-1, 0, 0), (0, 0, 1)), ((0, 1, 0), (1, 0, 0)), ((0, -1, 0), (1, 0, 0)),
             ((0, 0, 1), (1, 0, 0)), ((0, 0, -1), (-1, 0, 0)))


def box_face_normals(points, normals):
    """The normal map's world normal on the faces of a unit Mesh.box at CSG_CENTRE (u, v from 0 to 1 across each
    face, |∂P/∂u| = 1): the side is the one whose normal the oracle's normal is."""
    out = normals.copy()
    local = (points - CSG_CENTRE) / CSG_HALF
    for n, t in BOX_SIDES:
        n, t = np.asarray(n, np.float64), np.asarray(t, np.float64)
        b = np.cross(n, t)
        on = np.einsum("...i,i", normals, n) > 0.999
        uv = np.stack([(local[on] @ t + 1) / 2, (local[on] @ b + 1) / 2], -1)
        out[on] = mapped_normal(uv, (t, b, n))
    return out


@pytest.mark.parametrize("algorithm", CSG)
def test_csg_primitive_with_a_normal_map(renderer, algorithm):
    """CSG primitives shade through the surface slot: the box (Mesh.box, with uvs) of box − sphere carries the
    object's normal map, the hollow (the sphere, its own plain material) does not; Blinn-Phong at the exact
    Boolean's hit points with the normal the map describes on each face of the box."""
    key = ("csg normal map",)
    if key not in _SCENES:
        tree = cs.csg.solid(cs.Mesh.box((2 * CSG_HALF,) * 3)) - cs.csg.sphere(CSG_HOLE, 32, material=cs.Material(**CSG_BASE))
        scene = build_scene(True, cs.Material(**PROBE_BASE), cs.Material(**CSG_BASE, normal_map=NORMAL_MAP, normal_scale=NORMAL_SCALE),
                            tree=tree)
        scene.add_light(cs.DirectionalLight(direction=(-0.3, -0.4, -1.0), intensity=0.5))  # lights the box's face towards the camera
        _SCENES[key] = scene
    scene = _SCENES[key]
    frame = renderer.render(scene, CAMERA, recipe_for((algorithm,))).color[..., :3]
    mask, dirs, points, normals = csg_hits()
    on_box = np.any(np.abs(points - CSG_CENTRE) > CSG_HALF - 1e-3, axis=-1)  # on a face of the box, not in the hollow
    mapped = np.where(on_box[..., None], box_face_normals(points, normals), normals)
    material = scene.objects[2].material
    want = ref_shading.blinn_phong(points[mask], mapped[mask], EYE, material, scene.lights, SCENE_AMBIENT)
    plain = ref_shading.blinn_phong(points[mask], normals[mask], EYE, material, scene.lights, SCENE_AMBIENT)
    tolerance = 0.02
    err = _report(f"CSG ({algorithm}) with a normal map", frame[mask], want, tolerance)
    gap = np.abs(plain - want).max(-1)[on_box[mask]]
    print(f"  ({(mask & on_box).sum()} px on the box's faces, {(mask & ~on_box).sum()} on the hollow; with the plain normal "
          f"{100 * np.mean(gap > tolerance):.0f}% of the box's off by more than {tolerance})")
    assert (mask & on_box).sum() > 150 and (mask & ~on_box).sum() > 50 and np.mean(gap > tolerance) > 0.3
    assert np.mean(err < tolerance) >= 0.98


def test_csg_primitive_without_uvs_refuses_a_normal_map():
    """The shading pass draws a CSG object's primitives, not its stand-in box: a normal map reaching a primitive
    without uvs (csg.box is built without them) is refused as on a plain mesh — when the object is added, when
    its material is set, and for a primitive's own material."""
    with_map = cs.Material(**CSG_BASE, normal_map=NORMAL_MAP)
    scene = cs.Scene()
    with pytest.raises(InputError, match="needs texture coordinates"):
        scene.add(cs.csg.box(1.0) - cs.csg.sphere(0.6, 16), material=with_map, name="csg")
    plain = scene.add(cs.csg.solid(cs.Mesh.box((1, 1, 1))) - cs.csg.sphere(0.6, 16), name="csg")
    with pytest.raises(InputError, match="needs texture coordinates"):
        plain.material = with_map
    mapped = scene.add(cs.csg.solid(cs.Mesh.box((1, 1, 1))), material=with_map)
    with pytest.raises(InputError, match=r"\(primitive 'box'\)\W+ its material's normal map needs texture coordinates"):
        mapped.csg = cs.csg.box(1.0)
    with pytest.raises(InputError, match="needs texture coordinates"):
        scene.add(cs.csg.solid(cs.Mesh.box((1, 1, 1))) - cs.csg.sphere(0.6, 16, material=with_map))
    scene.add(cs.csg.solid(cs.Mesh.box((1, 1, 1))) - cs.csg.sphere(0.6, 16, material=cs.Material()), material=with_map)



# --------------------------------------------------------------------------- 6. Lafortune lobes (issue 11)
# The Lafortune BRDF slot with every other choice: the probe sphere and the CSG object in the isotropic preset, the
# ground (a mesh with uvs) in the anisotropic one (LAFORTUNE above).  Pairs with every member but the two shading
# models (Blinn-Phong shading leaves its lobes, frame-wide toon replaces them): each term shows where it should; then the
# exact compositions (shadows, reflection) and the oracle compositions against numpy's Lafortune formula
# (reference/checks.lafortune_colour: the paper's formula, written apart from the slot) at analytic hit points.

LAFORTUNE_PAIRS = [(LAFORTUNE, m) for m in MEMBERS if m not in SHADING]
LAFORTUNE_TRIPLES = [(LAFORTUNE, "map", "ao"), (LAFORTUNE, "environment-lighting", "volumes"), (LAFORTUNE, "csg-scs", "intervals"),
                     (LAFORTUNE, "reflection", "aa"), (LAFORTUNE, "contours", "planar")]


def brdf_slot_renders_every_term(renderer, members):
    """check_set for a BRDF slot's member (Lafortune, wrap) with the others."""
    failures = check_set(renderer, members)
    assert not failures, f"{' + '.join(members)}: a term is silently dropped: " + "; ".join(failures)


@pytest.mark.parametrize("members", LAFORTUNE_PAIRS + LAFORTUNE_TRIPLES, ids=["+".join(p) for p in LAFORTUNE_PAIRS + LAFORTUNE_TRIPLES])
def test_lafortune_renders_every_term(renderer, members):
    brdf_slot_renders_every_term(renderer, members)


@pytest.mark.parametrize("technique", SHADOWS)
def test_shadow_removes_exactly_its_lights_term_from_lafortune_lobes(renderer, technique):
    """As test_shadow_removes_exactly_its_lights_term, on the Lafortune materials (the anisotropic ground receives
    the planar and interval shadows), with and without their environment light and ambient occlusion."""
    shadow_composes(renderer, technique, ((LAFORTUNE,), (LAFORTUNE, "environment-lighting", "ao")), light_term_at_least=0.02)


def test_reflection_adds_r_times_env_minus_local_to_lafortune_lobes(renderer):
    """colour = (1 − r)·local + r·env(R) with a Lafortune local term too: frame(S + reflection) − (1 − r)·frame(S)
    on the probe is the same r·env(R) as under Blinn-Phong."""
    o = oracle(False)
    probe = o["covered"] & (o["ids"] == 1) & ~o["band"]
    seen = {c: render(renderer, c + ("reflection",)) - (1 - REFLECTIVITY) * render(renderer, c) for c in (("blinn-phong",), (LAFORTUNE,))}
    err = np.abs(seen[(LAFORTUNE,)] - seen[("blinn-phong",)]).max(-1)[probe]
    local_gap = np.abs(render(renderer, (LAFORTUNE,)) - render(renderer, ("blinn-phong",))).max(-1)[probe]
    print(f"r·env(R) from Lafortune vs Blinn-Phong frames: max {err.max():.2e} over {probe.sum()} px (the local terms differ by up to {local_gap.max():.3f})")
    assert local_gap.max() > 0.05 and err.max() < 1e-4


def ground_frame_tangents(count):
    """The ground's mesh tangent at every hit: T = +x, handedness +1 (B = N × T = −z)."""
    return np.broadcast_to(np.array([1.0, 0.0, 0.0, 1.0]), (count, 4))


def composed_oracle(scene, members, object_index, mask, points, colour_of, shadow_edge=2):
    """(colour, pixels to leave out) of `object_index`'s pixels in `mask` under `members`: colour_of(lights) the
    local colour there lit by `lights`; a shadowed light's term removed where the embree oracle says it is
    blocked (`shadow_edge` px about its edges left out); with AO, (A − 1)·ambient ⊙ scene ambient added (the
    bake's A at the hit points: AO scales the ambient term only)."""
    material = scene.objects[object_index].material
    colour = colour_of(scene.lights)
    skip = np.zeros(len(colour), bool)
    for i, technique in enumerate(shadow_assignment(members)):
        if technique is None:
            continue
        visible = oracle(False)["visible"][i]
        unlit = colour_of([light for k, light in enumerate(scene.lights) if k != i])
        colour = np.where(visible[mask][:, None], colour, unlit)
        skip |= boundary_band(visible | ~oracle(False)["covered"], shadow_edge)[mask]
    if "ao" in members:
        a = accessibility_at(scene, object_index, points, mask)[:, :1]
        colour = colour + (a - 1.0) * np.asarray(material.ambient) * np.asarray(SCENE_AMBIENT)
    return colour, skip


def lafortune_oracle(scene, members, object_index, mask, points, normals, tangents, shadow_edge=2):
    """(numpy colour of `object_index`'s pixels in `mask` under `members`, pixels to leave out, the environment part):
    checks.lafortune_colour with the embree oracle's visibility of a shadowed light, the bake's accessibility."""
    from chiaroscuro.reference.checks import lafortune_colour

    material = scene.objects[object_index].material
    p, n, t = points[mask], normals[mask], tangents
    radiance = sky if material.environment_lighting > 0 else None
    assert radiance is None or "ao" not in members, "the oracle's AO row has no environment light"
    _, env = lafortune_colour(p, n, t, EYE, material, scene.lights, SCENE_AMBIENT, radiance)
    colour, skip = composed_oracle(scene, members, object_index, mask, points,
                                   lambda lights: lafortune_colour(p, n, t, EYE, material, lights, SCENE_AMBIENT, radiance)[0],
                                   shadow_edge)
    return colour, skip, env


#: Environment rows: the lobes' light may be off by this fraction of itself (checks.LAFORTUNE_ENV_REL: the cube
#: map's prefiltered levels against the quadrature).
LAFORTUNE_CONTEXTS = {"lights": (), "map": ("map",), "volumes": ("volumes",), "ao": ("ao",), "environment-lighting": ("environment-lighting",)}


@pytest.mark.parametrize("context", LAFORTUNE_CONTEXTS)
def test_lafortune_lobes_match_numpy(renderer, context):
    """The isotropic probe (analytic sphere hits) and the anisotropic ground (analytic plane hits, T = +x) against
    numpy's Lafortune formula under each context: shadows by the embree oracle's visibility, ambient occlusion by
    the bake's A, environment light by quadrature of the sky (±LAFORTUNE_ENV_REL of it)."""
    from chiaroscuro.reference.checks import LAFORTUNE_ENV_REL

    members = (LAFORTUNE,) + LAFORTUNE_CONTEXTS[context]
    frame = render(renderer, members)
    scene = scene_for(members)
    blinn = render(renderer, LAFORTUNE_CONTEXTS[context] or ("blinn-phong",))
    tolerance = 0.02
    for name, index, (mask, dirs, points, normals), tangents in (
            ("isotropic probe", 1, probe_hits(), np.zeros((0, 4))),
            ("anisotropic ground", 0, ground_hits()[:3] + (np.broadcast_to(GROUND_FRAME[2], ground_hits()[2].shape),), None)):
        tangents = ground_frame_tangents(mask.sum()) if tangents is None else np.zeros((mask.sum(), 4))
        want, skip, env = lafortune_oracle(scene, members, index, mask, points, normals, tangents)
        got = frame[mask]
        allowed = tolerance + LAFORTUNE_ENV_REL * np.abs(env).max(-1)
        err = np.abs(got - want).max(-1)
        keep = ~skip
        print(f"Lafortune {name} × {context}: {keep.sum()} px, |GPU − numpy| median {np.median(err[keep]):.4f}, "
              f"p99 {np.quantile(err[keep], 0.99):.4f}; {100 * np.mean(err[keep] < allowed[keep]):.2f}% within {tolerance}"
              f"{' + ' + format(LAFORTUNE_ENV_REL, '.0%') + ' of the environment light' if env.any() else ''}")
        # the numpy formula is not Blinn-Phong's: the frame of the same scene in Blinn-Phong is far from it (where lit)
        gap = np.abs(blinn[mask] - want).max(-1)[keep]
        assert keep.sum() > 300 and np.mean(gap > tolerance) > 0.2
        if context == "environment-lighting" and index == 1:
            assert np.median(np.abs(env).max(-1)) > 0.05  # the environment's lobes are a real part of the colour
        if index == 0:  # the ground's lobes are anisotropic: the frame turned 90° about N (T = −z) is another colour
            turned, _, _ = lafortune_oracle(scene, members, index, mask, points, normals,
                                            np.broadcast_to(np.array([0.0, 0.0, -1.0, 1.0]), (mask.sum(), 4)))
            turned_gap = np.abs(turned - want).max(-1)[keep]
            print(f"  (the frame turned 90°: {100 * np.mean(turned_gap > tolerance):.0f}% of the ground off by more than {tolerance})")
            assert np.mean(turned_gap > tolerance) > 0.1
        assert np.mean(err[keep] < allowed[keep]) >= 0.98


@pytest.mark.parametrize("surface", SURFACES)
def test_lafortune_lobes_with_surface_detail(renderer, surface):
    """The anisotropic ground with each surface choice: numpy's Lafortune formula with the normal the map describes,
    the frame [t, n, b] the mesh's T = +x made orthogonal to that normal; with the plain normal it is not."""
    key = ("lafortune surface", surface)
    if key not in _SCENES:
        _SCENES[key] = build_scene(False, cs.Material(**PROBE_BASE), cs.Material(**CSG_BASE),
                                   ground=cs.Material(diffuse=LAFORTUNE_GROUND_DIFFUSE, brdf=ANISOTROPIC, **surface_choice(surface)))
    scene = _SCENES[key]
    frame = renderer.render(scene, CAMERA, recipe_for(())).color[..., :3]
    mask, dirs, points, normals = detail_hits(surface)
    tangents = ground_frame_tangents(mask.sum())
    want, _, _ = lafortune_oracle(scene, (), 0, mask, points, normals, tangents)
    _, _, plain_points, _ = ground_hits()
    unmapped, _, _ = lafortune_oracle(scene, (), 0, mask, plain_points, np.broadcast_to(GROUND_FRAME[2], plain_points.shape), tangents)
    agree, tolerance = SURFACE_AGREE[surface]
    err = _report(f"Lafortune (anisotropic) × {surface}", frame[mask], want, tolerance)
    gap = np.abs(unmapped - want).max(-1)
    print(f"  (with the plain normal: {100 * np.mean(gap > tolerance):.0f}% of the pixels off by more than {tolerance})")
    assert mask.sum() > 800 and np.mean(gap > tolerance) > 0.2
    assert np.mean(err < tolerance) >= agree


@pytest.mark.parametrize("algorithm", CSG)
def test_csg_with_lafortune_lobes(renderer, algorithm):
    """CSG pixels shade through the Lafortune slot like any surface: numpy's formula (isotropic preset) at the exact
    Boolean's hit points and normals."""
    members = (LAFORTUNE, algorithm)
    frame = render(renderer, members)
    scene = scene_for(members)
    mask, dirs, points, normals = csg_hits()
    want, _, _ = lafortune_oracle(scene, (), 2, mask, points, normals, np.zeros((mask.sum(), 4)))
    tolerance = 0.02
    err = _report(f"CSG ({algorithm}) × Lafortune", frame[mask], want, tolerance)
    assert mask.sum() > 200 and np.mean(err < tolerance) >= 0.98


# --------------------------------------------------------------------------- 7. subsurface scattering (issue 12)
# Depth-map absorption, frame-wide (`-t absorption`: every closed mesh without its own subsurface, here the probe
# sphere; the ground is open, the CSG object has no mesh of its own), with every other choice.  The transmitted
# light is added per light outside its shadow and outside the BRDF: with any context C,
# frame(C + absorption) − frame(C) = (1 − r)·Σ_i radiance_i · colour · exp(−σ·d_i), d_i the path inside the
# probe from where light i's ray enters it to the shaded point (reference/subsurface.transmitted_light, embree;
# the absorption maps hold the absorbing objects only), colour the probe's diffuse (Absorption's default), r
# the probe's mirror weight.  So the term shows in the probe's own shadow (its back
# side, N·L < 0, where the shadow techniques say the light is blocked), is the same under toon and Blinn-Phong,
# and ambient occlusion and environment light leave it alone (they scale / add other terms).

ABSORPTION = cs.Absorption()
ABSORPTION_CONTEXTS = {"blinn-phong": (), "toon": ("toon",), "ao": ("ao",), "map": ("map",), "volumes": ("volumes",),
                       "volumes-zpass": ("volumes-zpass",), "environment-lighting": ("environment-lighting",),
                       "reflection": ("reflection",)}
#: |GPU − numpy| of the transmitted term against the exact chord and exp (the 1-D table's fp16 texels, the maps'
#: depth), on the probe's pixels where no light that reaches them grazes the sphere: within GRAZING of N·L = 0 the
#: entry point's map depth, read bilinearly, is off by its slope × a texel (up to 0.035 here), which is the
#: absorption part's own oracle's business (thickness within 2 texels), not the composition's.
ABSORPTION_TOLERANCE, ABSORPTION_AGREE, GRAZING = 0.01, 0.98, 0.15
#: Between contexts the term must be the same to this (the maps are the same maps; float round-off of the sums).
ABSORPTION_SAME = 2e-3


def transmitted_oracle(scene, points):
    """Σ_i radiance_i · colour · exp(−σ·d_i) at points on the probe (reference/subsurface: d_i the embree path
    from where light i's ray enters the probe to the point; the colour the probe's diffuse, Absorption's default)."""
    from chiaroscuro.reference.subsurface import transmitted_light

    return transmitted_light(scene, points, {1: (ABSORPTION, np.ones(len(points), bool))})


def with_option(renderer, members, option) -> np.ndarray:
    """H×W×3 linear colour of `members` with a frame-wide options object (Absorption, TextureSpaceDiffusion) added."""
    scene = scene_for(members)
    recipe = recipe_for(members).with_(option)
    key = (id(scene), recipe)
    if key not in _FRAMES:
        _FRAMES[key] = renderer.render(scene, CAMERA, recipe).color[..., :3].copy()
    return _FRAMES[key]


def with_absorption(renderer, members):
    """(frame of `members` with frame-wide Absorption, frame without it)."""
    return with_option(renderer, members, ABSORPTION), render(renderer, members)


@pytest.mark.parametrize("context", ABSORPTION_CONTEXTS)
def test_absorption_adds_the_transmitted_light_whatever_the_context(renderer, context):
    """frame(C + absorption) − frame(C) is (1 − r)·the chord oracle, and (1 − r)·the change under plain Blinn-Phong;
    the term shows on the probe's back side, in the shadow the shadow techniques cast there."""
    members = ABSORPTION_CONTEXTS[context]
    frame, without = with_absorption(renderer, members)
    scene = scene_for(members)
    mask, _, points, normals = probe_hits(min_cos=0.2)
    mirror = REFLECTIVITY if "reflection" in members else 0.0
    want = (1.0 - mirror) * transmitted_oracle(scene, points[mask])
    back, grazing = np.zeros(mask.sum(), bool), np.zeros(mask.sum(), bool)
    for light in scene.lights:
        to_light, radiance = ref_shading.light_sample(light, points[mask])
        n_dot_l = np.einsum("ij,ij->i", normals[mask], to_light)
        back |= (n_dot_l < -GRAZING) & (radiance.max(-1) > 0.1)
        grazing |= (np.abs(n_dot_l) < GRAZING) & (radiance.max(-1) > 0.0)
    change = (frame - without)[mask]
    err = _report(f"absorption × {context}: the frame's change", change[~grazing], want[~grazing], ABSORPTION_TOLERANCE)
    plain, plain_without = with_absorption(renderer, ())
    same = np.abs(change - (1.0 - mirror) * (plain - plain_without)[mask]).max(-1)
    print(f"  ({back.sum()} px face away from a light that reaches them, the term there up to {want[back].max():.3f}; "
          f"against the change under Blinn-Phong: max {same.max():.1e} over {mask.sum()} px)")
    # The term is real where the probe shades itself: on its back side towards a light (the spot behind it).
    assert (back & ~grazing).sum() > 100 and np.median(want[back].max(-1)) > 0.05
    if context in SHADOWS:  # and those pixels are in the light's shadow by the embree oracle: the term is added there
        i = shadow_assignment(members).index(context)
        blocked = ~oracle(False)["visible"][i][mask]
        assert (blocked & (want.max(-1) > 0.05)).sum() > 100
    assert np.mean(err < ABSORPTION_TOLERANCE) >= ABSORPTION_AGREE
    assert same.max() < ABSORPTION_SAME


def test_absorption_leaves_the_ground_alone(renderer):
    """The ground is an open mesh: frame-wide absorption passes it by (no inside to measure)."""
    frame, without = with_absorption(renderer, ())
    o = oracle(False)
    ground = (o["ids"] == 0) & ~o["band"]
    assert ground.sum() > 2000 and np.abs(frame - without)[ground].max() < 1e-5


# Wrap lighting, frame-wide (`-t wrap`: every material's BRDF, the ground's, the probe's and the CSG object's), with
# every member but the two shading models (frame-wide wrap replaces Blinn-Phong and is refused beside toon): each
# term shows where it should; then against numpy's wrap formula (reference/subsurface.wrap_shading, written apart
# from the slot) at analytic hit points, under shadows (the embree oracle's visibility: the light wrapped past the
# terminator is the light's too, so a shadow removes it), AO (the bake's A scales the ambient term only),
# reflection (r·env(R) the same as under Blinn-Phong) and environment light (added as under Blinn-Phong).

WRAP_OPTIONS = cs.Wrap()
WRAP_PAIRS = [(WRAP, m) for m in MEMBERS if m not in SHADING]
WRAP_TRIPLES = [(WRAP, "map", "ao"), (WRAP, "environment-lighting", "volumes"), (WRAP, "csg-goldfeather", "planar"),
                (WRAP, "reflection", "aa"), (WRAP, "contours", "intervals")]


@pytest.mark.parametrize("members", WRAP_PAIRS + WRAP_TRIPLES, ids=["+".join(p) for p in WRAP_PAIRS + WRAP_TRIPLES])
def test_wrap_renders_every_term(renderer, members):
    brdf_slot_renders_every_term(renderer, members)


def test_wrap_is_refused_beside_toon(tmp_path, capsys):
    """Frame-wide wrap lighting and toon shading both choose every material's BRDF: one sentence, exit 2, no file."""
    from chiaroscuro.cli import main

    scene = scene_for(())
    with pytest.raises(InputError, match="replaces the BRDF"):
        cs.Renderer(32, 24).render(scene, CAMERA, recipe_from_techniques(["wrap", "toon"]))
    out = tmp_path / "out.png"
    assert main(["render", "translucent-opaque", "--size", "32x24", "-o", str(out), "-t", "wrap", "-t", "toon"]) == 2
    err = capsys.readouterr().err
    assert "replaces the BRDF" in err and "Traceback" not in err and not out.exists()


WRAP_CONTEXTS = {"lights": (), "map": ("map",), "volumes": ("volumes",), "ao": ("ao",)}
#: Pixels within 0.01 of numpy: the shadow map darkens 6 % of the probe's sunlit pixels (23 of 384, N·L 0.17–0.51,
#: by up to 0.04: the PCF and slope bias where the sun grazes the sphere, LIT_AGREE's artifact, larger under wrap
#: because the wrapped light is stronger there), measured here.
WRAP_AGREE = {"lights": 0.98, "map": 0.93, "volumes": 0.98, "ao": 0.98}


def wrap_oracle(scene, members, object_index, mask, points, normals, shadow_edge=2):
    material = scene.objects[object_index].material
    p, n = points[mask], normals[mask]
    return composed_oracle(scene, members, object_index, mask, points,
                           lambda lights: subsurface_reference.wrap_shading(p, n, EYE, material, lights, SCENE_AMBIENT, WRAP_OPTIONS),
                           shadow_edge)


@pytest.mark.parametrize("context", WRAP_CONTEXTS)
def test_wrap_matches_numpy(renderer, context):
    """The probe (analytic sphere hits) and the ground (analytic plane hits) against numpy's wrap lighting under
    each context; the same frame in Blinn-Phong is far from it (the test can tell the two apart)."""
    members = (WRAP,) + WRAP_CONTEXTS[context]
    frame = render(renderer, members)
    scene = scene_for(members)
    blinn = render(renderer, WRAP_CONTEXTS[context] or ("blinn-phong",))
    tolerance = 0.01
    for name, index, (mask, _, points, normals) in (("probe", 1, probe_hits()),
                                                    ("ground", 0, ground_hits()[:3] + (np.broadcast_to(GROUND_FRAME[2], ground_hits()[2].shape),))):
        want, skip = wrap_oracle(scene, members, index, mask, points, normals)
        keep = ~skip
        err = _report(f"wrap {name} × {context}", frame[mask][keep], want[keep], tolerance)
        gap = np.abs(blinn[mask] - want).max(-1)[keep]
        print(f"  (Blinn-Phong's frame: {100 * np.mean(gap > tolerance):.0f}% of the pixels off by more than {tolerance})")
        assert keep.sum() > 300 and np.mean(gap > tolerance) > 0.3
        assert np.mean(err < tolerance) >= WRAP_AGREE[context]


@pytest.mark.parametrize("term", ["reflection", "environment-lighting"])
def test_environment_terms_are_added_to_wrap_as_to_blinn_phong(renderer, term):
    """colour = (1 − r)·local + r·env(R) (+ albedo·E(N) for environment light), whatever the BRDF: the frame's change
    when the term joins is the same under wrap lighting as under Blinn-Phong, where the local terms differ."""
    o = oracle(False)
    where = o["covered"] & ~o["band"] & (o["ids"] == 1)  # the probe wears the term
    keep = 1.0 - REFLECTIVITY if term == "reflection" else 1.0
    seen = {c: render(renderer, c + (term,)) - keep * render(renderer, c) for c in (("blinn-phong",), (WRAP,))}
    err = np.abs(seen[(WRAP,)] - seen[("blinn-phong",)]).max(-1)[where]
    local_gap = np.abs(render(renderer, (WRAP,)) - render(renderer, ("blinn-phong",))).max(-1)[where]
    print(f"{term}'s change under wrap vs Blinn-Phong: max {err.max():.2e} over {where.sum()} px (the local terms differ "
          f"by up to {local_gap.max():.3f}, the change is up to {np.abs(seen[(WRAP,)]).max():.3f})")
    assert local_gap.max() > 0.05 and np.abs(seen[(WRAP,)]).max() > 0.05 and err.max() < 1e-4


@pytest.mark.parametrize("algorithm", CSG)
def test_csg_with_wrap(renderer, algorithm):
    """CSG pixels shade through the wrap slot like any surface: numpy's wrap lighting at the exact Boolean's hits."""
    members = (WRAP, algorithm)
    frame = render(renderer, members)
    scene = scene_for(members)
    mask, _, points, normals = csg_hits()
    want, _ = wrap_oracle(scene, (), 2, mask, points, normals)
    tolerance = 0.02
    err = _report(f"CSG ({algorithm}) × wrap", frame[mask], want, tolerance)
    assert mask.sum() > 200 and np.mean(err < tolerance) >= 0.98


# Texture-space diffusion, frame-wide (`-t diffusion`: every mesh with a non-overlapping uv layout and no subsurface
# of its own: here the ground, whose uvs span the 6 m plane once; the probe has no uvs), with a profile scale that
# makes its widest Gaussian 0.27 m (the skin profile's 2.7 mm × 100), so the blur shows at 96 × 72.  The ground's
# diffuse becomes albedo ⊙ (R ∗ E)(p): E = Σ_i vis_i·radiance_i·max(N·L_i, 0) over the plane, R d'Eon's sum of
# Gaussians; the numpy oracle computes E on a grid of its own (the sun's shadow by an analytic ray-sphere test),
# convolves it with each Gaussian (scipy's gaussian_filter, not the slot's sparse taps) and samples it at analytic
# plane hits.  A shadow map's shadow is blurred with the light (the light map is shadowed), AO scales the ambient
# term only.

DIFFUSION_SCALE = 0.1
DIFFUSION = cs.TextureSpaceDiffusion(scale=DIFFUSION_SCALE)
DIFFUSION_CONTEXTS = {"lights": (), "map": ("map",), "ao": ("ao",)}
#: |GPU − numpy|: float round-off on smooth light (measured max 5e-5); at the shadow map's shadow edge its PCF and
#: the slot's sparse taps (d'Eon's, ⌈3σ/4⌉ texels apart) on a sharp step (measured p99 0.009).
DIFFUSION_TOLERANCE = {"lights": CHANGED, "ao": CHANGED, "map": 0.01, "volumes": 0.01, "planar": 0.01}
#: The oracle's irradiance grid over the plane (cells per side) and the pixels left out near the plane's edge,
#: where the light map's gutter, not the plane, lies under the blur.
DIFFUSION_GRID, DIFFUSION_EDGE = 768, 0.8


#: Shadow techniques whose visibility is a screen-space mask: the uv-space light map cannot read it, so a light they
#: shadow is left out of the light map and shaded by the BRDF's own diffuse with its shadow, undiffused.
SCREEN_SPACE_SHADOWS = ("volumes", "volumes-zpass", "planar")


def diffused_irradiance(scene, members, points):
    """(R ∗ E) at ground points (N×3): E on the oracle's grid, each light's term zero where the probe blocks it
    if that light is shadowed in `members`, blurred by each Gaussian of DIFFUSION's profile (variance v·scale²);
    plus, unblurred at the points themselves, the lights shadowed in screen space."""
    from scipy.ndimage import gaussian_filter, map_coordinates

    cell = GROUND_SIZE / DIFFUSION_GRID
    centres = (np.arange(DIFFUSION_GRID) + 0.5) * cell - GROUND_SIZE / 2
    x, z = np.meshgrid(centres, centres, indexing="ij")
    grid = np.stack([x, np.zeros_like(x), z], -1).reshape(-1, 3)
    irradiance = np.zeros((len(grid), 3))
    sharp = np.zeros((len(points), 3))
    for i, light in enumerate(scene.lights):
        technique = shadow_assignment(members)[i]
        at = points if technique in SCREEN_SPACE_SHADOWS else grid
        to_light, radiance = ref_shading.light_sample(light, at)
        lit = np.maximum(to_light[:, 1], 0.0)
        if technique is not None:
            lit = np.where(np.isfinite(rc.ray_sphere(at, to_light, PROBE_CENTRE, PROBE_RADIUS)), 0.0, lit)
        if technique in SCREEN_SPACE_SHADOWS:
            sharp += radiance * lit[:, None]
        else:
            irradiance += radiance * lit[:, None]
    irradiance = irradiance.reshape(DIFFUSION_GRID, DIFFUSION_GRID, 3)
    diffused = np.zeros_like(irradiance)
    for variance, weight in DIFFUSION.profile:
        sigma = np.sqrt(variance) * DIFFUSION.scale / cell
        diffused += np.asarray(weight) * np.stack([gaussian_filter(irradiance[..., c], sigma, mode="nearest") for c in range(3)], -1)
    at = ((points[:, [0, 2]] + GROUND_SIZE / 2) / cell - 0.5).T
    return sharp + np.stack([map_coordinates(diffused[..., c], at, order=1, mode="nearest") for c in range(3)], -1)


@pytest.mark.parametrize("context", list(DIFFUSION_CONTEXTS) + ["volumes", "planar"])
def test_diffusion_blurs_the_grounds_light(renderer, context):
    """The ground's colour is ambient (× A with AO) + albedo ⊙ (R ∗ E), the shadow map's shadow blurred into E; the
    frame without the diffusion differs from it at the shadow's and the spot's edges (the test can tell them apart)."""
    members = DIFFUSION_CONTEXTS.get(context, (context,))
    frame = with_option(renderer, members, DIFFUSION)
    scene = scene_for(members)
    mask, _, points, _ = ground_hits()
    mask &= np.all(np.abs(points[..., [0, 2]]) < GROUND_SIZE / 2 - DIFFUSION_EDGE, axis=-1)
    ground = scene.objects[0].material
    want = np.asarray(ground.ambient) * np.asarray(SCENE_AMBIENT) + np.asarray(ground.diffuse) * diffused_irradiance(scene, members, points[mask])
    if "ao" in members:
        a = accessibility_at(scene, 0, points, mask)[:, :1]
        want = want + (a - 1.0) * np.asarray(ground.ambient) * np.asarray(SCENE_AMBIENT)
    tolerance = DIFFUSION_TOLERANCE[context]
    err = _report(f"diffusion (ground) × {context}", frame[mask], want, tolerance)
    sharp = np.abs(render(renderer, members)[mask] - want).max(-1)
    print(f"  (without the diffusion: {(sharp > tolerance).sum()} px off by more than {tolerance}, up to {sharp.max():.3f})")
    assert mask.sum() > 1500 and (sharp > tolerance).sum() >= 40
    assert np.mean(err < tolerance) >= 0.98


#: Depth-map absorption beside hatching once crashed the process (lavapipe, a segmentation fault in the frame's
#: submit with spot or point lights: an early return before the depth map's read in absorption.wgsl's thickness);
#: the row runs in a child process so a crash fails it instead of the test run.
def test_absorption_beside_hatching_renders(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "out.png"
    run = subprocess.run([sys.executable, "-m", "chiaroscuro.cli", "render", "spheres", "--size", "48x36", "-o", str(out),
                          "-t", "absorption", "-t", "hatching-screen"], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and out.exists(), f"exit {run.returncode}: {run.stderr[-300:]}"
