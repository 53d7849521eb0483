"""`chiaroscuro` command line: render, info, gallery, bench.

Exit status 0 on success, 2 with one sentence on a user error (never a
traceback), and no partial output file.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from .errors import ChiaroscuroError, InputError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors: one sentence, exit 2
        raise InputError(f"{message} (see `chiaroscuro {self.prog.split()[-1]} --help`)" if " " in self.prog else message)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        raise InputError(f"--size must look like WIDTHxHEIGHT (e.g. 640x480), got {text!r}") from None


def _vec3(text: str, what: str) -> tuple:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        v = ()
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise InputError(f"{what} must be three numbers separated by commas (e.g. 0,1,4), got {text!r}")
    return v


def scene_for(source: str):
    """A demo scene by name, or the scene of a mesh file (its materials, default lights, a framing camera)."""
    from .scene import demo_scene, demo_scene_names, load_scene

    if source in demo_scene_names():
        return demo_scene(source)
    path = Path(source)
    if not path.suffix and not path.exists():
        return demo_scene(source)  # raises the unknown-scene error listing the names
    if path.suffix.lower() in (".csg", ".scad"):  # OpenSCAD models, drawn by image-space CSG
        from .techniques.csg.openscad import scene_from_openscad

        return scene_from_openscad(path)
    return load_scene(path)


def _save_atomically(image, out: Path):
    """Write to a temporary file beside the target and rename, so a failure leaves nothing behind."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".chiaroscuro-", suffix=out.suffix, dir=out.parent)
    os.close(fd)
    try:
        image.save(tmp)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def cmd_render(args) -> int:
    from PIL import Image

    from .render import Renderer, recipe_from_techniques
    from .scene import Camera

    out = Path(args.output)
    if out.suffix.lower() not in IMAGE_SUFFIXES:
        raise InputError(f"output file must end in one of {', '.join(IMAGE_SUFFIXES)}, got {out.name!r}")
    width, height = _size(args.size)
    recipe = recipe_from_techniques(args.technique or ["blinn-phong"])
    from .gallery import debug_image, view_names

    if args.view not in view_names():
        raise InputError(f"unknown --view {args.view!r}; choose one of {', '.join(view_names())}")
    scene = scene_for(args.scene)
    camera = scene.camera
    if args.eye or args.target:
        eye = _vec3(args.eye, "--eye") if args.eye else tuple(camera.eye)
        target = _vec3(args.target, "--target") if args.target else tuple(camera.eye + camera.forward)
        if np.allclose(eye, target):
            raise InputError("--eye and --target must be different points")
        camera = Camera.look_at(eye, target, (0, 1, 0), fov_y=camera.fov_y, near=camera.near, far=camera.far)
    frame = Renderer(width, height).render(scene, camera, recipe)
    image = frame.image() if args.view == "color" else Image.fromarray(debug_image(frame, args.view))
    if out.suffix.lower() in (".jpg", ".jpeg", ".bmp"):
        image = image.convert("RGB")
    _save_atomically(image, out)
    t = frame.timings
    print(f"wrote {out} ({width}x{height}, {scene.triangle_count:,} triangles, passes: {', '.join(frame.passes)}, GPU {t['gpu_ms']:.2f} ms)")
    return 0


def cmd_view(args) -> int:
    from .render import recipe_from_techniques
    from .viewer import Viewer

    width, height = _size(args.size)
    recipe = recipe_from_techniques(args.technique or ["blinn-phong"])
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


def cmd_gallery(args) -> int:
    from .gallery import build_gallery

    width, height = _size(args.size)
    index = build_gallery(args.output, width, height, progress=lambda s: print(s, flush=True))
    print(f"gallery: {index.resolve()}")
    return 0


def cmd_bench(args) -> int:
    from .bench import format_table, run_bench, total_frames, write_json

    width, height = _size(args.size)
    if args.frames < 1:
        raise InputError(f"--frames must be at least 1, got {args.frames}")
    from tqdm import tqdm

    with tqdm(total=total_frames(args.frames), unit="frame", desc="bench", file=sys.stderr, dynamic_ncols=True) as bar:
        report = run_bench(width, height, args.frames, bar=bar)
    print(format_table(report))
    if args.json:
        write_json(report, args.json)
        print(f"wrote {args.json}")
    return 0


def cmd_bake(args) -> int:
    from .bake.intervals import SunPath, bake_intervals

    out = Path(args.output)
    if out.suffix.lower() != ".npz":
        raise InputError(f"the bake's output file must end in .npz, got {out.name!r}")
    scene = scene_for(args.scene)
    path = getattr(scene, "sun_path", None) or SunPath()
    if args.elevation is not None or args.azimuth is not None:
        path = SunPath(path.elevation if args.elevation is None else args.elevation,
                       path.azimuth if args.azimuth is None else args.azimuth, path.light)
    bake = bake_intervals(scene, args.resolution, args.steps, path=path)
    try:
        bake.save(out)  # atomic: a temporary file renamed into place, or nothing
    except OSError as exc:  # the bake itself is in the disk cache: running again with another -o costs no rays
        raise InputError(f"cannot write the bake to {out} ({exc.strerror or exc}: {exc.filename or out}); "
                         "choose a writable -o file") from None
    how = "from the cache" if bake.from_cache else f"{bake.rays_cast:,} rays in {bake.seconds:.2f} s, {bake.rays_per_second / 1e6:.1f} M rays/s"
    print(f"wrote {out} (occlusion intervals of {len(bake.objects)} objects, {args.resolution}² texels, {args.steps} steps; {how})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .render import TECHNIQUES
    from .scene import demo_scene_names

    p = _Parser(prog="chiaroscuro", description="Advanced real-time GPU rendering techniques on WebGPU.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    r = sub.add_parser("render", help="render a built-in scene or a mesh file to an image")
    r.add_argument("scene", metavar="SCENE_OR_MESH_FILE",
                   help=f"a built-in scene ({', '.join(demo_scene_names())}) or a mesh file (.obj .ply .stl .off .glb .gltf)")
    r.add_argument("-t", "--technique", action="append", metavar="TECHNIQUE", help=f"one of: {', '.join(sorted(TECHNIQUES))} (repeatable)")
    r.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480)")
    r.add_argument("--eye", help="camera position x,y,z")
    r.add_argument("--target", help="point the camera looks at x,y,z")
    r.add_argument("-o", "--output", default="out.png", help="output image (default out.png)")
    r.add_argument("--view", default="color", help="what to write: color (default), or a debug view: normal, depth, object_id, "
                   "or a technique's (e.g. shadow_map0, shadow_volume_count), as the gallery's cards show them")
    r.set_defaults(func=cmd_render)
    v = sub.add_parser("view", help="open a window: orbit (left drag), pan (right drag), zoom (wheel)")
    v.add_argument("scene", metavar="SCENE_OR_MESH_FILE", help="a built-in scene or a mesh file")
    v.add_argument("-t", "--technique", action="append", metavar="TECHNIQUE", help="as for render (repeatable)")
    v.add_argument("--size", default="960x640", help="window size WIDTHxHEIGHT")
    v.set_defaults(func=cmd_view)
    i = sub.add_parser("info", help="the WebGPU adapter, backend, features and limits")
    i.add_argument("--json", action="store_true", help="print as JSON")
    i.set_defaults(func=cmd_info)
    g = sub.add_parser("gallery", help="render one card per technique into an HTML gallery")
    g.add_argument("-o", "--output", default="gallery", help="output folder (default gallery/)")
    g.add_argument("--size", default="640x480", help="card image size WIDTHxHEIGHT")
    g.set_defaults(func=cmd_gallery)
    b = sub.add_parser("bench", help="GPU/CPU/wall ms per frame per technique, against the floor")
    b.add_argument("--size", default="1024x768", help="WIDTHxHEIGHT (default 1024x768)")
    b.add_argument("--frames", type=int, default=20, help="timed frames per row after warm-up (default 20)")
    b.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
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
    return p


def main(argv=None) -> int:
    os.environ.setdefault("XDG_RUNTIME_DIR", tempfile.gettempdir())
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            parser.print_help()
            return 2
        return args.func(args)
    except ChiaroscuroError as exc:
        print(f"chiaroscuro: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
