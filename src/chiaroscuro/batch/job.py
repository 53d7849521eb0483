"""A batch job: what to render or bake, read from a JSON or TOML file (or a dict), checked whole before any
work starts, and expanded into numbered frames.

Keys (JSON shown; TOML takes the same tables):

    {"scene": "sundial",                      # a built-in scene, {"file": "model.obj", "ground": true},
                                              # or {"factory": "package.module:function" or "file.py:function",
                                              #     "args": {...}}: each worker calls it for its Scene
     "camera": {"turntable": {"frames": 24, "degrees": 360}},   # or {"keyframes": [...], "frames": N}; omitted:
                                              # the scene's camera
     "techniques": ["shadow-map"],            # -t names; a list of lists renders each list (a recipe) in turn
     "sweep": {"sun_time": {"from": 0, "to": 1, "steps": 5}},  # Recipe fields: a list of values or from/to/steps
     "size": "512x512",                       # or "sizes": ["64x64", [128, 96]]
     "outputs": ["color.png", "depth.npy"],   # AOV.format: color.png (8-bit sRGB), color.png16 (16-bit linear),
                                              # color.npy, and depth / normal / position / object_id .npy
     "video": {"fps": 24},                    # also an MP4 per recipe and size (imageio + imageio-ffmpeg)
     "output": "renders/sundial",             # the output folder (manifest.json, frames/, video/)
     "frames_per_task": 4}                    # frames one task renders with one worker's Renderer

A bake job has "bake" instead of camera/techniques/sweep/outputs:
    {"scene": "sundial", "bake": {"kind": "intervals", "resolution": 256, "steps": 256}, "output": "bakes/sundial"}
    {"scene": "ambient", "bake": {"kind": "ambient", "rays": 256, "max_distance": null, "seed": 0}, ...}
with "vertices_per_task" / "texels_per_task" for the size of each task.

Frames are numbered in this order: recipe, size, sweep point, camera frame (the camera varies fastest).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ..errors import InputError, OutputError
from ..files import check_output_folder

#: AOV -> the file formats it can be written in.
OUTPUTS = {"color": ("png", "png16", "npy"), "depth": ("npy",), "normal": ("npy",), "position": ("npy",),
           "object_id": ("npy",)}
JOB_KEYS = ("scene", "camera", "techniques", "sweep", "size", "sizes", "outputs", "video", "output", "frames_per_task",
            "bake", "vertices_per_task", "texels_per_task", "seed")
BAKE_KINDS = {"ambient": ("rays", "max_distance", "seed"), "intervals": ("resolution", "steps")}
MAX_FRAMES = 1_000_000
MAX_SIDE = 16384


@dataclass(frozen=True)
class CameraSpec:
    """One frame's camera: None fields take the scene camera's (all None: the scene's camera itself)."""

    eye: object = None  # (x, y, z), a TurntableEye, or None
    target: tuple | None = None
    fov: float | None = None

    def camera(self, scene):
        from ..scene import Camera

        base = scene.camera
        if self.eye is None and self.target is None and self.fov is None:
            return base
        target = self.target if self.target is not None else scene_target(base)
        eye = self.eye.resolve(base.eye, target) if isinstance(self.eye, TurntableEye) else \
            self.eye if self.eye is not None else tuple(base.eye)
        return Camera.look_at(eye, target, (0, 1, 0), fov_y=self.fov if self.fov is not None else base.fov_y,
                              near=base.near, far=base.far, fit_to_scene=base.fit_to_scene)


def scene_target(camera) -> tuple:
    """The point a scene's camera looks at (its eye + forward × target distance, 1 when it has none)."""
    return tuple(float(v) for v in camera.eye + camera.forward * (camera.target_distance or 1.0))


@dataclass(frozen=True)
class Frame:
    """One numbered frame of a job: its recipe (technique names), size, sweep values and camera."""

    index: int
    techniques: tuple
    size: tuple
    sweep: tuple  # ((field, value), ...)
    camera_index: int
    camera: CameraSpec

    @property
    def name(self) -> str:
        return f"{self.index:05d}"

    @property
    def group(self) -> tuple:
        """Frames of one group share a recipe and a size: one worker's Renderer and pipelines serve them all."""
        return self.techniques, self.size

    def recipe(self):
        from ..render import recipe_from_techniques

        recipe = recipe_from_techniques(list(self.techniques))
        return recipe.with_(**dict(self.sweep)) if self.sweep else recipe

    def describe(self) -> dict:
        return {"frame": self.index, "name": self.name, "techniques": list(self.techniques), "size": list(self.size),
                "sweep": dict(self.sweep), "camera": self.camera_index}


@dataclass(frozen=True)
class Job:
    """A checked job (see the module docstring); `spec` is the job as given, normalised (what the manifest keeps)."""

    spec: dict
    scene: object  # a demo name, {"file": ...} or {"factory": ..., "args": ...}
    output: Path
    frames: tuple = ()
    outputs: tuple = ()  # ((aov, format), ...)
    video: dict | None = None
    frames_per_task: int = 4
    bake: dict | None = None
    per_task: int = 0
    seed: int = 0
    cameras: tuple = field(default=(), repr=False)

    @property
    def key(self) -> str:
        """A hash of what the job makes (not where, nor how it is split): a folder holds one job's results."""
        content = {k: v for k, v in self.spec.items() if k not in ("output", "frames_per_task", "vertices_per_task", "texels_per_task")}
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]

    def sequences(self) -> dict:
        """(techniques, size) -> its frames in order: one video each."""
        out: dict = {}
        for f in self.frames:
            out.setdefault(f.group, []).append(f)
        return out


def load_job(source, output=None) -> Job:
    """A Job from a .json / .toml file, a dict, or a Job; `output` overrides the job's output folder."""
    if isinstance(source, Job):
        return source if output is None else check_job(dict(source.spec, output=str(output)))
    if isinstance(source, (str, Path)):
        spec = read_job_file(Path(source))
    elif isinstance(source, dict):
        spec = dict(source)
    else:
        raise InputError(f"a batch job must be a job file, a dict or a Job, got {type(source).__name__}")
    if output is not None:
        spec["output"] = str(output)
    return check_job(spec)


def read_job_file(path: Path) -> dict:
    if not path.is_file():
        raise InputError(f"no job file at {path}")
    text = path.read_text(encoding="utf-8", errors="replace")
    if path.suffix.lower() == ".toml":
        import tomllib

        try:
            spec = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"the job file {path} is not valid TOML: {exc}") from None
    elif path.suffix.lower() == ".json":
        try:
            spec = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"the job file {path} is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from None
    else:
        raise InputError(f"a job file must end in .json or .toml, got {path.name!r}")
    if not isinstance(spec, dict):
        raise InputError(f"the job file {path} must hold one JSON object (keys: {', '.join(JOB_KEYS)})")
    if isinstance(spec.get("scene"), dict) and "file" in spec["scene"]:  # a model file is found beside the job file
        model = Path(str(spec["scene"]["file"]))
        if not model.is_absolute() and not model.exists():
            spec["scene"] = dict(spec["scene"], file=str(path.parent / model))
    return spec


# -- checking ------------------------------------------------------------------------------------------------
def check_job(spec: dict) -> Job:
    unknown = [k for k in spec if k not in JOB_KEYS]
    if unknown:
        raise InputError(f"unknown job key {unknown[0]!r}; a job has: {', '.join(JOB_KEYS)}")
    if "output" not in spec:
        raise InputError("the job needs an \"output\" folder")
    output = _output_folder(spec["output"])
    scene = _scene(spec.get("scene"))
    normal = {"scene": scene, "output": str(output)}
    if "bake" in spec:
        extra = [k for k in ("camera", "techniques", "sweep", "size", "sizes", "outputs", "video") if k in spec]
        if extra:
            raise InputError(f"a bake job takes no {extra[0]!r}; bake jobs and render jobs are separate")
        bake = _bake(spec["bake"])
        what = "vertices_per_task" if bake["kind"] == "ambient" else "texels_per_task"
        other = "texels_per_task" if what == "vertices_per_task" else "vertices_per_task"
        if other in spec:
            raise InputError(f"a {bake['kind']} bake is split by {what}, not {other}")
        per_task = _whole(spec.get(what, 1 << 14), what, 1, 1 << 30)
        normal.update(bake=bake, **{what: per_task})
        return Job(normal, scene, output, bake=bake, per_task=per_task, seed=int(bake.get("seed", 0)))
    if "size" in spec and "sizes" in spec:
        raise InputError("give \"size\" or \"sizes\", not both")
    sizes = [_size(s) for s in (spec["sizes"] if "sizes" in spec else [spec.get("size", "640x480")])]
    if not sizes:
        raise InputError("\"sizes\" must name at least one size")
    recipes = _technique_lists(spec.get("techniques", ["blinn-phong"]))
    sweep = _sweep(spec.get("sweep", {}))
    cameras = _cameras(spec.get("camera"))
    outputs = _outputs(spec.get("outputs", ["color.png"]))
    video = _video(spec.get("video"), outputs)
    per_task = _whole(spec.get("frames_per_task", 4), "frames_per_task", 1, 10_000)
    names = [k for k, _ in sweep]
    points = list(itertools.product(*[values for _, values in sweep])) or [()]
    count = len(recipes) * len(sizes) * len(points) * len(cameras)
    if count > MAX_FRAMES:
        raise InputError(f"the job has {count:,} frames, more than the {MAX_FRAMES:,} one job may; split it")
    frames = []
    for techniques, size, point, (c, camera) in itertools.product(recipes, sizes, points, enumerate(cameras)):
        frames.append(Frame(len(frames), tuple(techniques), size, tuple(zip(names, point)), c, camera))
    for f in {(f.techniques, f.sweep): f for f in frames}.values():
        f.recipe()  # a bad sweep value or a clash of techniques: one sentence now, before any worker starts
    normal.update(techniques=[list(t) for t in recipes], sizes=[list(s) for s in sizes],
                  sweep={k: list(v) for k, v in sweep}, camera=spec.get("camera"),
                  outputs=[f"{a}.{f}" for a, f in outputs], video=video, frames_per_task=per_task)
    return Job(normal, scene, output, tuple(frames), tuple(outputs), video, per_task, cameras=tuple(cameras))


def _output_folder(value) -> Path:
    if not isinstance(value, (str, os.PathLike)):
        raise InputError(f"the job's \"output\" must be a folder name, got {value!r}")
    # Absolute: workers on this machine start in other working directories.
    folder = check_output_folder(os.fspath(value), "batch output folder").absolute()
    nearest = next(p for p in (folder, *folder.parents) if p.exists())
    if not os.access(nearest, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write the batch output folder {folder}: {nearest} is not writable; choose another \"output\"")
    return folder


def _scene(value):
    from ..render.registry import demo_scene_names

    if isinstance(value, str):
        if value not in demo_scene_names():
            raise InputError(f"unknown scene {value!r}; built-in scenes: {', '.join(demo_scene_names())} "
                             "(a model file is {\"file\": \"model.obj\"})")
        return value
    if isinstance(value, dict) and set(value) <= {"file", "ground"} and isinstance(value.get("file"), str):
        if not Path(value["file"]).is_file():
            raise InputError(f"the job's scene file {value['file']} does not exist")
        if not isinstance(value.get("ground", False), bool):
            raise InputError(f"the scene's \"ground\" must be true or false, got {value['ground']!r}")
        return {"file": str(Path(value["file"]).resolve()), "ground": value.get("ground", False)}
    if isinstance(value, dict) and set(value) <= {"factory", "args"} and isinstance(value.get("factory"), str):
        args = value.get("args", {})
        if not isinstance(args, dict):
            raise InputError(f"the scene factory's \"args\" must be a table of keyword arguments, got {args!r}")
        from .worker import scene_factory

        scene_factory(value["factory"])  # importable and callable, or one sentence now
        factory = value["factory"]
        module, _, name = factory.rpartition(":")
        if module.endswith(".py"):  # a file: workers find it wherever they start
            factory = f"{Path(module).resolve()}:{name}"
        return {"factory": factory, "args": args}
    raise InputError("the job's \"scene\" must be a built-in scene name, {\"file\": \"model.obj\"} or "
                     f"{{\"factory\": \"module:function\"}}, got {value!r}")


def _whole(value, what, lo, hi) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise InputError(f"\"{what}\" must be a whole number from {lo} to {hi}, got {value!r}")
    return value


def _number(value, what) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _point(value, what) -> tuple:
    if not (isinstance(value, (list, tuple)) and len(value) == 3):
        raise InputError(f"{what} must be three numbers [x, y, z], got {value!r}")
    return tuple(_number(v, what) for v in value)


def _size(value) -> tuple:
    if isinstance(value, str):
        try:
            w, h = (int(v) for v in value.lower().split("x"))
        except ValueError:
            raise InputError(f"a size must look like \"WIDTHxHEIGHT\" (e.g. \"512x512\") or [w, h], got {value!r}") from None
    elif isinstance(value, (list, tuple)) and len(value) == 2 and all(isinstance(v, int) and not isinstance(v, bool) for v in value):
        w, h = value
    else:
        raise InputError(f"a size must look like \"WIDTHxHEIGHT\" (e.g. \"512x512\") or [w, h], got {value!r}")
    if not (1 <= w <= MAX_SIDE and 1 <= h <= MAX_SIDE):
        raise InputError(f"a size's sides must be from 1 to {MAX_SIDE} pixels, got {w}x{h}")
    return (w, h)


def _technique_lists(value) -> list:
    from ..render.registry import cli_names

    if isinstance(value, list) and value and all(isinstance(v, str) for v in value):
        lists = [value]
    elif isinstance(value, list) and value and all(isinstance(v, list) for v in value):
        lists = value
    else:
        raise InputError(f"\"techniques\" must be a list of -t names or a list of such lists, got {value!r}")
    known = cli_names()
    for names in lists:
        for name in names:
            if not isinstance(name, str) or name not in known:
                raise InputError(f"unknown technique {name!r}; available: {', '.join(sorted(known))}")
    return [tuple(names) for names in lists]


def _sweep(value) -> list:
    from ..render.recipe import Recipe

    if not isinstance(value, dict):
        raise InputError(f"\"sweep\" must be a table of Recipe fields to values, e.g. {{\"sun_time\": [0, 0.5, 1]}}, got {value!r}")
    known = [f.name for f in fields(Recipe)]
    out = []
    for name, values in value.items():
        if name not in known:
            raise InputError(f"cannot sweep {name!r}: it is not a Recipe field (e.g. sun_time, exposure, samples)")
        if isinstance(values, dict):
            if set(values) != {"from", "to", "steps"}:
                raise InputError(f"the sweep of {name} must be a list of values or {{\"from\", \"to\", \"steps\"}}, got {values!r}")
            steps = _whole(values["steps"], f"sweep {name} steps", 1, MAX_FRAMES)
            lo, hi = _number(values["from"], f"sweep {name} from"), _number(values["to"], f"sweep {name} to")
            values = [float(v) for v in np.linspace(lo, hi, steps)]
        if not isinstance(values, list) or not values:
            raise InputError(f"the sweep of {name} must be a non-empty list of values, got {values!r}")
        out.append((name, tuple(values)))
    return out


def _cameras(value) -> list:
    if value is None:
        return [CameraSpec()]
    if not (isinstance(value, dict) and len(value) in (1, 2)):
        raise InputError(f"\"camera\" must be {{\"turntable\": {{...}}}} or {{\"keyframes\": [...], \"frames\": N}}, got {value!r}")
    if "turntable" in value:
        t = value["turntable"]
        if len(value) != 1 or not isinstance(t, dict) or set(t) - {"frames", "degrees", "eye", "target", "fov"}:
            raise InputError(f"a turntable is {{\"frames\": N, \"degrees\": 360, \"eye\": [x,y,z], \"target\": [x,y,z], \"fov\": 45}}, got {t!r}")
        return [CameraSpec(*spec) for spec in turntable_points(
            _whole(t.get("frames", 24), "turntable frames", 1, MAX_FRAMES), _number(t.get("degrees", 360.0), "turntable degrees"),
            None if "eye" not in t else _point(t["eye"], "the turntable's eye"),
            None if "target" not in t else _point(t["target"], "the turntable's target"),
            None if "fov" not in t else _fov(t["fov"]))]
    if "keyframes" in value:
        keys = value["keyframes"]
        frames = _whole(value.get("frames", 0), "the keyframed camera's frames", 1, MAX_FRAMES) if "frames" in value else None
        if set(value) - {"keyframes", "frames"} or not isinstance(keys, list) or len(keys) < 1:
            raise InputError(f"keyframes are {{\"keyframes\": [{{\"frame\": 0, \"eye\": [x,y,z], \"target\": [x,y,z], \"fov\": 40}}, ...], \"frames\": N}}, got {value!r}")
        return keyframe_cameras(keys, frames)
    raise InputError(f"\"camera\" must be {{\"turntable\": {{...}}}} or {{\"keyframes\": [...], \"frames\": N}}, got {value!r}")


def _fov(value) -> float:
    fov = _number(value, "a camera's fov")
    if not 0 < fov < 180:
        raise InputError(f"a camera's fov must be between 0 and 180 degrees, got {value!r}")
    return fov


def turntable_points(frames: int, degrees: float, eye, target, fov) -> list:
    """(eye, target, fov) of each turntable frame: the eye turned about the vertical axis through the target by
    degrees × k / frames.  A None eye / target is resolved against the scene camera on the worker, so it is
    turned there (`TurntableEye`)."""
    return [(TurntableEye(eye, target, degrees * k / frames), target, fov) for k in range(frames)]


@dataclass(frozen=True)
class TurntableEye:
    """A turntable frame's eye: `eye` (None: the scene camera's) turned by `angle` degrees about the vertical
    axis through `target` (None: the scene camera's target)."""

    eye: tuple | None
    target: tuple | None
    angle: float

    def resolve(self, base_eye, base_target) -> tuple:
        eye = np.asarray(self.eye if self.eye is not None else base_eye, np.float64)
        centre = np.asarray(self.target if self.target is not None else base_target, np.float64)
        a = math.radians(self.angle)
        d = eye - centre
        x, z = d[0] * math.cos(a) + d[2] * math.sin(a), -d[0] * math.sin(a) + d[2] * math.cos(a)
        return (float(centre[0] + x), float(eye[1]), float(centre[2] + z))


def keyframe_cameras(keys: list, frames: int | None) -> list:
    """Cameras interpolated linearly (eye, target, fov) between keyframes at their "frame" numbers."""
    checked = []
    for i, key in enumerate(keys):
        if not isinstance(key, dict) or set(key) - {"frame", "eye", "target", "fov"} or "eye" not in key or "target" not in key:
            raise InputError(f"keyframe {i} must be {{\"frame\": n, \"eye\": [x,y,z], \"target\": [x,y,z], \"fov\": 40}}, got {key!r}")
        at = _whole(key.get("frame", i), f"keyframe {i}'s frame", 0, MAX_FRAMES)
        checked.append((at, np.array(_point(key["eye"], f"keyframe {i}'s eye")), np.array(_point(key["target"], f"keyframe {i}'s target")),
                        _fov(key["fov"]) if "fov" in key else None))
    checked.sort(key=lambda k: k[0])
    if len({k[0] for k in checked}) != len(checked):
        raise InputError("two keyframes have the same frame number")
    if any(k[3] is None for k in checked) and any(k[3] is not None for k in checked):
        raise InputError("give every keyframe a \"fov\" or none of them")
    total = frames if frames is not None else checked[-1][0] + 1
    out = []
    for n in range(total):
        after = next((k for k in checked if k[0] >= n), checked[-1])
        before = next((k for k in reversed(checked) if k[0] <= n), checked[0])
        w = 0.0 if after[0] == before[0] else (n - before[0]) / (after[0] - before[0])
        w = min(max(w, 0.0), 1.0)
        eye, target = (1 - w) * before[1] + w * after[1], (1 - w) * before[2] + w * after[2]
        if np.allclose(eye, target):
            raise InputError(f"the keyframed camera's eye and target meet at frame {n}; move them apart")
        fov = None if before[3] is None else (1 - w) * before[3] + w * after[3]
        out.append(CameraSpec(tuple(float(v) for v in eye), tuple(float(v) for v in target), fov))
    return out


def _outputs(value) -> list:
    if not isinstance(value, list) or not value:
        raise InputError(f"\"outputs\" must be a non-empty list such as [\"color.png\", \"depth.npy\"], got {value!r}")
    out = []
    for item in value:
        aov, _, fmt = str(item).partition(".")
        if aov not in OUTPUTS or fmt not in OUTPUTS[aov]:
            choices = ", ".join(f"{a}.{f}" for a, fs in OUTPUTS.items() for f in fs)
            raise InputError(f"unknown output {item!r}; choose from {choices}")
        if (aov, fmt) not in out:
            out.append((aov, fmt))
    return out


def _video(value, outputs):
    if value is None or value is False:
        return None
    if value is True:
        value = {}
    if not isinstance(value, dict) or set(value) - {"fps", "quality"}:
        raise InputError(f"\"video\" must be true or {{\"fps\": 24, \"quality\": 8}}, got {value!r}")
    if ("color", "png") not in outputs:
        raise InputError("a video is made from the color.png frames: add \"color.png\" to \"outputs\"")
    fps = _number(value.get("fps", 24), "the video's fps")
    quality = _number(value.get("quality", 8), "the video's quality")
    if not (0 < fps <= 240 and 0 <= quality <= 10):
        raise InputError(f"the video's fps must be in (0, 240] and quality in [0, 10], got {fps:g} and {quality:g}")
    try:
        import imageio  # noqa: F401
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise InputError("a video needs imageio and imageio-ffmpeg: pip install 'chiaroscuro[video]'") from None
    return {"fps": fps, "quality": quality}


def _bake(value) -> dict:
    if not isinstance(value, dict) or value.get("kind") not in BAKE_KINDS:
        raise InputError(f"\"bake\" must be {{\"kind\": \"ambient\" or \"intervals\", ...}}, got {value!r}")
    allowed = BAKE_KINDS[value["kind"]]
    extra = [k for k in value if k != "kind" and k not in allowed]
    if extra:
        raise InputError(f"a {value['kind']} bake takes {', '.join(allowed)}, not {extra[0]!r}")
    return dict(value)
