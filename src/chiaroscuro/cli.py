"""`chiaroscuro` command line: render, view, info, techniques, gallery, bench, bake, batch.

Exit status 0 on success, 2 with one sentence on a user error (never a
traceback), and no partial output file.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from .errors import ChiaroscuroError, InputError, OutputError
from .files import check_output_file, check_output_folder, write_atomically

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
#: `bench --frames` at most: more only runs for hours.
MAX_BENCH_FRAMES = 10_000


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors: one sentence, exit 2
        raise InputError(f"{message} (see `chiaroscuro {self.prog.split()[-1]} --help`)" if " " in self.prog else message)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        raise InputError(f"--size must look like WIDTHxHEIGHT (e.g. 640x480), got {text!r}") from None


def _three_numbers(text: str) -> tuple | None:
    """x,y,z as three finite floats, else None."""
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        return None
    return v if len(v) == 3 and all(math.isfinite(x) for x in v) else None


def _vec3(text: str, what: str) -> tuple:
    v = _three_numbers(text)
    if v is None:
        raise InputError(f"{what} must be three numbers separated by commas (e.g. 0,1,4), got {text!r}")
    return v


def _number(text: str, what: str, low: float, high: float, whole: bool = False, open_low: bool = True):
    """A flag's number within (low, high] (or [low, high] when not open_low), else one sentence."""
    try:
        value = int(text) if whole else float(text)
    except ValueError:
        value = None
    inside = value is not None and math.isfinite(value) and (value > low if open_low else value >= low) and value <= high
    if not inside:
        kind = "a whole number" if whole else "a number"
        span = f"greater than {low:g} and at most {high:g}" if open_low else f"from {low:g} to {high:g}"
        raise InputError(f"{what} must be {kind} {span}, got {text!r}")
    return value


def _colour(text: str, what: str) -> tuple:
    v = _three_numbers(text)
    if v is None or min(v) < 0.0:
        raise InputError(f"{what} must be three non-negative numbers r,g,b (linear, 1 = white; e.g. 1,0.5,0), got {text!r}")
    return v


def is_demo(source: str) -> bool:
    """Whether SCENE_OR_MESH_FILE names a built-in scene (a bare word that is no file counts as one)."""
    from .render.registry import demo_scene_names

    path = Path(source)
    return source in demo_scene_names() or (not path.suffix and not path.exists())


def scene_for(source: str, ground: bool = False):
    """A demo scene by name, or the scene of a mesh file (its materials, default lights, a framing camera);
    `ground`: a receiver plane under it (framing.add_ground)."""
    from .render.registry import demo_scene
    from .scene import load_scene
    from .scene.framing import add_ground

    path = Path(source)
    if is_demo(source):
        scene = demo_scene(source)  # an unknown name raises the error listing the names
    elif path.suffix.lower() in (".csg", ".scad"):  # OpenSCAD models, drawn by image-space CSG
        from .techniques.csg.openscad import scene_from_openscad

        scene = scene_from_openscad(path)
    else:
        return load_scene(path, ground=ground)
    if ground:
        add_ground(scene)
    return scene


def _camera_for(args, scene):
    """The scene's camera, or one from --eye/--target (near/far then follow the scene), with --fov."""
    from .scene import Camera

    camera = scene.camera
    if args.eye is not None or args.target is not None:  # an empty --eye "" is an error, not "no --eye"
        eye = _vec3(args.eye, "--eye") if args.eye is not None else tuple(camera.eye)
        target = _vec3(args.target, "--target") if args.target is not None else tuple(camera.eye + camera.forward * (camera.target_distance or 1.0))
        if np.allclose(eye, target):
            raise InputError("--eye and --target must be different points")
        camera = Camera.look_at(eye, target, (0, 1, 0), fov_y=camera.fov_y, near=camera.near, far=camera.far, fit_to_scene=True)
    if args.fov is not None:
        camera = replace(camera, fov_y=args.fov)
    return camera


def _recipe_for(args):
    """The -t techniques (conflicting ones are an error), then --samples and --focus over them."""
    from .render import recipe_from_techniques

    recipe = recipe_from_techniques(args.technique or ["blinn-phong"])
    if args.samples is not None:
        recipe = recipe.with_(samples=args.samples)
    if args.focus is not None:
        recipe = recipe.with_(focus_distance=args.focus)
    return recipe


def _check_render_flags(args):
    """Parse the number flags (so a bad one fails before any loading)."""
    args.fov = None if args.fov is None else _number(args.fov, "--fov", 0.0, 179.0)
    args.samples = None if args.samples is None else _number(args.samples, "--samples", 1, 1024, whole=True, open_low=False)
    args.focus = None if args.focus is None else _number(args.focus, "--focus", 0.0, 1e9)
    args.background = None if args.background is None else _colour(args.background, "--background")


# -- exposure and tone mapping of the 8-bit image (render, view) ------------------------------------
def _add_exposure_flags(parser):
    from .render.recipe import TONE_MAPPINGS

    parser.add_argument("--exposure", type=float, default=1.0, help="multiply the linear colour before tone mapping (default 1)")
    parser.add_argument("--tone-mapping", default="none", choices=TONE_MAPPINGS, help="how colour above 1 becomes 8-bit (default none: clip)")


def _with_exposure(recipe, args):
    return recipe.with_(exposure=args.exposure, tone_mapping=args.tone_mapping)


def cmd_render(args) -> int:
    from PIL import Image

    from .gallery import debug_image, view_names
    from .render import Renderer

    out = Path(args.output)
    if out.suffix.lower() not in IMAGE_SUFFIXES:
        raise InputError(f"output file must end in one of {', '.join(IMAGE_SUFFIXES)}, got {out.name!r}")
    check_output_file(out)  # a folder in the way fails now, not after the render
    width, height = _size(args.size)
    _check_render_flags(args)
    if args.view not in view_names():
        raise InputError(f"unknown --view {args.view!r}; choose one of {', '.join(view_names())}")
    recipe = _with_exposure(_recipe_for(args), args)
    # A file's model alone has nothing to cast shadows on: a receiver under it by default with shadows
    # (built-in scenes have their own ground; --ground adds one anyway).
    ground = args.ground if args.ground is not None else recipe.shadows is not None and not is_demo(args.scene)
    scene = scene_for(args.scene, ground=ground)
    if args.background is not None:
        scene.background = args.background
    if "environment" in (args.technique or ()) and scene.environment is None:
        from .techniques.environment.scenes import sky_environment

        scene.environment = sky_environment()  # asked for an environment, has none: the procedural sky
    camera = _camera_for(args, scene)
    frame = Renderer(width, height).render(scene, camera, recipe)
    image = frame.image() if args.view == "color" else Image.fromarray(debug_image(frame, args.view))
    if out.suffix.lower() in (".jpg", ".jpeg", ".bmp"):
        image = image.convert("RGB")
    write_atomically(out, image.save)  # no partial file on failure; the umask's mode
    t = frame.timings
    print(f"wrote {out} ({width}x{height}, {scene.triangle_count:,} triangles, passes: {', '.join(frame.passes)}, GPU {t['gpu_ms']:.2f} ms)")
    return 0


def cmd_view(args) -> int:
    from .render import recipe_from_techniques
    from .viewer import Viewer

    width, height = _size(args.size)
    recipe = _with_exposure(recipe_from_techniques(args.technique or ["blinn-phong"]), args)  # conflicting -t: an error, as for render
    Viewer(scene_for(args.scene), recipe, size=(width, height), title=f"chiaroscuro — {args.scene}").run()
    return 0


def cmd_info(args) -> int:
    from .gpu import get_gpu

    info = get_gpu().describe()
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"adapter:  {info['adapter']}")
    print(f"type:     {info['adapter_type']}  (lavapipe / llvmpipe report CPU)")
    print(f"backend:  {info['backend']}")
    print(f"depth-stencil format: {info['depth_stencil_format']}")
    print(f"features used: {', '.join(info['features']) or '(none)'}")
    print(f"all adapter features: {', '.join(info['all_adapter_features'])}")
    print("limits:")
    for k, v in info["limits"].items():
        print(f"  {k}: {v}")
    return 0


def cmd_techniques(args) -> int:
    """Every -t name, by the technique record that brings it, with its description."""
    from .render import registry

    from .render.shading import MaterialSlot

    for record in registry.records():
        print(f"{record.name}:")
        for name, (description, _) in record.cli_names.items():
            print(f"  {name:<22} {description}")
        chosen = [f"{s.kind} {s.name!r}" for s in record.slots if isinstance(s, MaterialSlot)]
        if chosen:  # a material's own choices (Material(brdf=…), Material(surface=…)): no -t name
            print(f"  {'(per material)':<22} {', '.join(chosen)}")
    return 0


def cmd_gallery(args) -> int:
    from .gallery import build_gallery

    width, height = _size(args.size)
    check_output_folder(args.output, "gallery's output folder")
    index = build_gallery(args.output, width, height, progress=lambda s: print(s, flush=True))
    print(f"gallery: {index.resolve()}")
    return 0


def cmd_bench(args) -> int:
    from .bench import format_table, run_bench, total_frames, write_json

    width, height = _size(args.size)
    if not 1 <= args.frames <= MAX_BENCH_FRAMES:
        raise InputError(f"--frames must be at least 1 and at most {MAX_BENCH_FRAMES}, got {args.frames}")
    if args.json is not None:
        check_output_file(args.json, "--json file")
    from tqdm import tqdm

    from .gpu import get_gpu
    from .gpu.targets import check_size

    check_size(get_gpu(), width, height)  # a bad size fails before the progress bar starts

    with tqdm(total=total_frames(args.frames, scaling=args.scaling), unit="round", desc="bench", file=sys.stderr,
              dynamic_ncols=True) as bar:
        report = run_bench(width, height, args.frames, bar=bar, scaling=args.scaling)
    print(format_table(report))
    if args.json:
        write_atomically(args.json, lambda tmp: write_json(report, tmp))
        print(f"wrote {args.json}")
    return 0


def cmd_bake(args) -> int:
    from .bake.intervals import SunPath, bake_intervals

    out = Path(args.output)
    if out.suffix.lower() != ".npz":
        raise InputError(f"the bake's output file must end in .npz, got {out.name!r}")
    check_output_file(out, "bake's output file")
    scene = scene_for(args.scene)
    path = getattr(scene, "sun_path", None) or SunPath()
    if args.elevation is not None or args.azimuth is not None:
        path = SunPath(path.elevation if args.elevation is None else args.elevation,
                       path.azimuth if args.azimuth is None else args.azimuth, path.light)
    bake = bake_intervals(scene, args.resolution, args.steps, path=path)
    try:
        bake.save(out)  # atomic: a temporary file renamed into place, or nothing
    except OutputError as exc:  # the bake itself is in the disk cache: running again with another -o costs no rays
        raise OutputError(f"{exc}; choose a writable -o file (the bake is kept in the cache)") from None
    how = "from the cache" if bake.from_cache else f"{bake.rays_cast:,} rays in {bake.seconds:.2f} s, {bake.rays_per_second / 1e6:.1f} M rays/s"
    print(f"wrote {out} (occlusion intervals of {len(bake.objects)} objects, {args.resolution}² texels, {args.steps} steps; {how})")
    return 0


def cmd_batch(args) -> int:
    from .batch import run_batch

    env = {}
    if args.lp_threads is not None:
        env["LP_NUM_THREADS"] = str(_number(args.lp_threads, "--lp-threads", 1, 1024, whole=True, open_low=False))
    workers = _number(args.workers, "--workers", 1, 1024, whole=True, open_low=False)
    threads = _number(args.threads_per_worker, "--threads-per-worker", 1, 1024, whole=True, open_low=False)
    if args.scheduler is not None and (env or args.workers != "2"):
        raise InputError("--workers and --lp-threads start a local cluster; with --scheduler the cluster's own workers run the job")
    result = run_batch(args.jobfile, output=args.output, scheduler=args.scheduler, workers=workers, threads_per_worker=threads,
                       worker_env=env, progress=not args.quiet)
    what = "ranges" if result.bake is not None else "frames"
    print(f"wrote {result.folder} ({result.done_now} {what} now, {result.skipped} finished before; "
          f"manifest {result.manifest.name}{''.join(f', video {v.name}' for v in result.video)})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .render.registry import cli_names, demo_scene_names

    p = _Parser(prog="chiaroscuro", description="Advanced real-time GPU rendering techniques on WebGPU.")
    p.add_argument("--version", action="version", version=f"chiaroscuro {_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    r = sub.add_parser("render", help="render a built-in scene or a mesh file to an image")
    r.add_argument("scene", metavar="SCENE_OR_MESH_FILE",
                   help=f"a built-in scene ({', '.join(demo_scene_names())}) or a mesh file (.obj .ply .stl .off .glb .gltf)")
    r.add_argument("-t", "--technique", action="append", metavar="TECHNIQUE",
                   help=f"one of: {', '.join(sorted(cli_names()))} (repeatable; two that choose the same thing "
                        "differently, e.g. two shadow techniques, are an error)")
    r.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480)")
    r.add_argument("--eye", help="camera position x,y,z")
    r.add_argument("--target", help="point the camera looks at x,y,z (and, with -t dof, the distance in focus)")
    r.add_argument("--fov", metavar="DEGREES", help="vertical field of view in degrees (default: the scene's, 40 for mesh files)")
    r.add_argument("--samples", metavar="N", help="jittered sub-frames averaged for antialiasing, 1 to 1024 (default: the techniques', 1)")
    r.add_argument("--focus", metavar="DISTANCE", help="depth of field (-t dof): the distance that stays sharp (default: the camera's target)")
    r.add_argument("--background", metavar="R,G,B", help="background colour, linear r,g,b (1 = white; default: the scene's)")
    r.add_argument("--ground", action=argparse.BooleanOptionalAction, default=None,
                   help="a receiver plane under the model for shadows to fall on (default: on for a mesh or OpenSCAD file "
                        "with a shadow technique)")
    r.add_argument("-o", "--output", default="out.png", help="output image (default out.png; missing folders are created)")
    r.add_argument("--view", default="color", help="what to write: color (default), or a debug view: normal, depth, object_id, "
                   "or a technique's (e.g. shadow_map0, shadow_volume_count), as the gallery's cards show them")
    _add_exposure_flags(r)
    r.set_defaults(func=cmd_render)
    v = sub.add_parser("view", help="open a window: orbit (left drag), pan (right drag), zoom (wheel)")
    v.add_argument("scene", metavar="SCENE_OR_MESH_FILE", help="a built-in scene or a mesh file")
    v.add_argument("-t", "--technique", action="append", metavar="TECHNIQUE", help="as for render (repeatable)")
    v.add_argument("--size", default="960x640", help="window size WIDTHxHEIGHT")
    _add_exposure_flags(v)
    v.set_defaults(func=cmd_view)
    i = sub.add_parser("info", help="the WebGPU adapter, backend, features and limits")
    i.add_argument("--json", action="store_true", help="print as JSON")
    i.set_defaults(func=cmd_info)
    t = sub.add_parser("techniques", help="list the -t names of every technique, with what each does")
    t.set_defaults(func=cmd_techniques)
    g = sub.add_parser("gallery", help="render one card per technique into an HTML gallery")
    g.add_argument("-o", "--output", default="gallery", help="output folder (default gallery/)")
    g.add_argument("--size", default="640x480", help="card image size WIDTHxHEIGHT")
    g.set_defaults(func=cmd_gallery)
    b = sub.add_parser("bench", help="wall/CPU/GPU ms per frame per technique, interleaved with floor frames")
    b.add_argument("--size", default="1024x768", help="WIDTHxHEIGHT (default 1024x768)")
    b.add_argument("--frames", type=int, default=20, help="timed frames per row after warm-up (default 20)")
    b.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    b.add_argument("--scaling", action="store_true",
                   help="also sweep the peer scene over 12.8k-937k triangles and 512²-2048² pixels against the "
                        "raw Blinn-Phong pipeline (minutes longer)")
    b.set_defaults(func=cmd_bench)
    k = sub.add_parser("bake", help="precompute a technique's textures (occlusion intervals) into an .npz file")
    k.add_argument("kind", choices=["intervals"], help="intervals: the sun's visible intervals per texel (shadows='intervals')")
    k.add_argument("scene", metavar="SCENE_OR_MESH_FILE", help="a built-in scene (e.g. sundial) or a mesh file with uvs")
    k.add_argument("-o", "--output", required=True, help="output file (.npz)")
    k.add_argument("--resolution", type=int, default=256, help="texels per side of each object's textures (default 256)")
    k.add_argument("--steps", type=int, default=256, help="rays per texel, steps along the sun's path (default 256)")
    k.add_argument("--elevation", type=float, help="the sun's highest elevation in degrees (default: the scene's sun path, else 60)")
    k.add_argument("--azimuth", type=float, help="turn of the sun's path about y in degrees (default: the scene's, else 0)")
    k.set_defaults(func=cmd_bake)
    a = sub.add_parser("batch", help="render frame sequences, sweeps and bakes from a job file on Dask distributed (resumable)")
    a.add_argument("jobfile", metavar="JOBFILE", help="the job: a .json or .toml file (see the README's batch section)")
    a.add_argument("-o", "--output", help="output folder (default: the job's \"output\")")
    a.add_argument("--scheduler", metavar="tcp://HOST:8786", help="run on an existing Dask cluster (`dask scheduler`, `dask worker`) "
                   "instead of a local one")
    a.add_argument("--workers", default="2", help="worker processes of the local cluster (default 2)")
    a.add_argument("--threads-per-worker", default="1", help="threads of each local worker (default 1)")
    a.add_argument("--lp-threads", metavar="N", help="LP_NUM_THREADS of each local worker: lavapipe's rasteriser threads")
    a.add_argument("-q", "--quiet", action="store_true", help="no progress bar or dashboard link")
    a.set_defaults(func=cmd_batch)
    return p


def _version() -> str:
    from . import __version__  # the running code's own version (an installed copy's metadata may be older)

    return __version__


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """The library's own warnings as one line each (`chiaroscuro: warning: …`); others as Python shows them."""
    from .errors import ChiaroscuroWarning

    if issubclass(category, ChiaroscuroWarning):
        print(f"chiaroscuro: warning: {' '.join(str(message).split())}", file=sys.stderr)
    else:
        _python_show_warning(message, category, filename, lineno, file, line)


_python_show_warning = warnings.showwarning


def main(argv=None) -> int:
    shown, warnings.showwarning = warnings.showwarning, _show_warning
    try:
        return _main(argv)
    finally:
        warnings.showwarning = shown


def _main(argv) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):  # usage on stderr, as for any usage error; --help prints it on stdout
            raise InputError("choose a command: render, view, info, techniques, gallery, bench, bake or batch (see `chiaroscuro --help`)")
        return args.func(args)
    except ChiaroscuroError as exc:
        print(f"chiaroscuro: {' '.join(str(exc).split())}", file=sys.stderr)  # one line, whatever a parser's message held
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
