"""The two render backends on the same scenes: ms per frame, a contact sheet, and the
ground-truth checks of the test suite run on each backend's dataset.

    python bench/photoreal.py [--scenes 2] [--frames 2] [--samples 16] [--out runs/photoreal]
        [--sheet SHEET.png] [--scene ycbv_novel]

Generates ``scenes x frames`` of the scene config (``--scene``, ycbv_novel) at 640x480 (sensor noise off, so the
images are the renderers') with render.backend=pyrender and =blenderproc, then per dataset:
depth inside each visible mask on the posed model surface (median distance < 1 mm and 90th
percentile < 3 mm: the tests' bar), each instance's mask re-rendered from scene_gt.json
(IoU > 0.99), and for Blender its own object-index pass against the dataset's visible masks
(IoU and the shift of the mask centroid, px). Prints a table and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

from ossid.configs import load_named
from sim.assets import load_object
from sim.bop import open_bop
from sim.config import GenerateConfig
from sim.generate import generate
from sim.generate.sampling import build_scene, object_table
from sim.photoreal import BlenderRenderer, BlenderSettings
from sim.render import Renderer
from sim.transforms import backproject, invert_T, transform_points
from sim.types import Intrinsics, SceneObject


def surface_distance(mesh: trimesh.Trimesh, pts: np.ndarray) -> np.ndarray:
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
        o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)),
    )
    return scene.compute_distance(o3d.core.Tensor(pts.astype(np.float32))).numpy()


def gt_checks(root: Path) -> dict:
    """The tests' ground-truth checks (tests/test_generate.py) over a whole dataset."""
    obs, gt = open_bop(root, "test")
    meshes = {
        i: trimesh.Trimesh(m.vertices_mm / 1000.0, m.faces, process=False)
        for i, m in obs.models().items()
    }
    names = json.loads((root / "models" / "models_names.json").read_text())
    depth_ok = depth_n = mask_ok = mask_n = 0
    worst_iou = 1.0
    o = obs.observation(0, 0)
    h, w = o.depth_mm.shape
    with Renderer(Intrinsics(w, h, o.K)) as r:
        for s in obs.scene_ids():
            for im in obs.image_ids(s):
                o = obs.observation(s, im)
                for inst in gt.instances(s, im):
                    mv = gt.mask_visib(s, im, inst.gt_index)
                    if mv.sum() >= 20:
                        pts = backproject(o.depth_mm / 1000.0, o.K, mv)
                        d = surface_distance(
                            meshes[inst.obj_id], transform_points(invert_T(inst.T_cam_obj_m), pts)
                        )
                        depth_n += 1
                        depth_ok += np.median(d) < 1e-3 and np.percentile(d, 90) < 3e-3
                    full = gt.mask(s, im, inst.gt_index)
                    if full.sum() >= 20:
                        asset = load_object(names[str(inst.obj_id)])
                        r.set_scene(
                            [SceneObject(asset.name, inst.obj_id, inst.T_cam_obj_m)], [asset]
                        )
                        again = r.render(np.eye(4)).masks_visib[0]
                        iou = (again & full).sum() / (again | full).sum()
                        worst_iou = min(worst_iou, float(iou))
                        mask_n += 1
                        mask_ok += iou > 0.99
    return {
        "depth_on_surface": f"{depth_ok}/{depth_n}",
        "masks_rerendered": f"{mask_ok}/{mask_n}",
        "worst_rerender_iou": round(worst_iou, 4),
    }


def index_agreement(cfg: GenerateConfig, settings: BlenderSettings) -> dict:
    """Blender's object-index pass of scene 0's frames against the pyrender masks the
    dataset holds: per visible instance (>= 50 px) IoU and centroid shift (px)."""
    scene, assets = build_scene(cfg, 0, *object_table(cfg))
    ious, shifts = [], []
    with BlenderRenderer(scene.intrinsics, settings) as b:
        b.set_scene(scene.objects, assets, scene.environment)
        for T in scene.T_world_cams:
            out = b.render(T)
            for k, m in enumerate(out.masks_visib):
                bm = b.last_index == k + 1
                if m.sum() < 50 or bm.sum() == 0:
                    continue
                ious.append((m & bm).sum() / (m | bm).sum())
                c1 = np.argwhere(m).mean(0)
                c2 = np.argwhere(bm).mean(0)
                shifts.append(c2 - c1)
    shifts = np.array(shifts)
    return {
        "instances": len(ious),
        "iou_median": round(float(np.median(ious)), 4),
        "iou_min": round(float(np.min(ious)), 4),
        "centroid_shift_px_mean_yx": [round(float(x), 3) for x in shifts.mean(0)],
        "centroid_shift_px_abs_median": round(float(np.median(np.abs(shifts))), 3),
    }


def contact_sheet(roots: dict[str, Path], labels: dict[str, str], out: Path, width=320) -> None:
    """One row per backend: every frame of its dataset, ``width`` pixels wide, labelled."""
    from PIL import ImageDraw

    rows = []
    for name, root in roots.items():
        obs, _ = open_bop(root, "test")
        tiles = []
        for s in obs.scene_ids():
            for im in obs.image_ids(s):
                rgb = Image.fromarray(obs.observation(s, im).rgb)
                tiles.append(rgb.resize((width, width * 3 // 4), Image.LANCZOS))
        row = Image.fromarray(np.concatenate([np.asarray(t) for t in tiles], 1))
        draw = ImageDraw.Draw(row)
        draw.rectangle([0, 0, 8 + 7 * len(labels[name]), 16], fill=(0, 0, 0))
        draw.text((4, 2), labels[name], fill=(255, 255, 255))
        rows.append(np.asarray(row))
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate(rows, 0)).save(out, quality=90)


def textured_bop_model(models: Path) -> None:
    """A user's BOP model with its own texture: a can (mm) whose texture (its label, text on
    stripes) is mapped by texture_u/v in the PLY and named by ``comment TextureFile``."""
    from PIL import ImageDraw

    models.mkdir(parents=True, exist_ok=True)
    img = Image.new("RGB", (512, 256), (235, 200, 40))
    draw = ImageDraw.Draw(img)
    for k in range(0, 256, 64):
        draw.rectangle([0, k, 511, k + 24], fill=(180, 20, 30))
    for x in range(0, 512, 128):
        draw.text((x + 30, 110), "OSSID", fill=(20, 20, 120))
    img = img.resize((1024, 512), Image.NEAREST)
    img.save(models / "obj_000001.png")
    can = trimesh.creation.cylinder(radius=35.0, height=110.0, sections=64)
    can.unmerge_vertices()
    v = can.vertices
    u = (np.arctan2(v[:, 1], v[:, 0]) / (2 * np.pi)) % 1.0
    w = (v[:, 2] + 55.0) / 110.0
    # faces whose corners straddle the u seam: move the small side past 1
    for f in can.faces:
        if u[f].max() - u[f].min() > 0.5:
            u[f[u[f] < 0.5]] += 1.0
    lines = [
        "ply",
        "format ascii 1.0",
        "comment TextureFile obj_000001.png",
        f"element vertex {len(v)}",
        *[f"property float {p}" for p in ("x", "y", "z", "texture_u", "texture_v")],
        f"element face {len(can.faces)}",
        "property list uchar int vertex_indices",
        "end_header",
    ]
    lines += [f"{a} {b} {c} {uu} {ww}" for (a, b, c), uu, ww in zip(v, u, w)]
    lines += [f"3 {a} {b} {c}" for a, b, c in can.faces]
    (models / "obj_000001.ply").write_text("\n".join(lines) + "\n")
    info = {"1": {"diameter": 130.0, "symmetries_continuous": []}}
    (models / "models_info.json").write_text(json.dumps(info))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=2)
    ap.add_argument("--frames", type=int, default=2)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--scene", default="ycbv_novel", help="scene config: a shipped name or YAML")
    ap.add_argument("--out", default="runs/photoreal")
    ap.add_argument("--sheet", default=None, help="write the contact sheet PNG here")
    ap.add_argument(
        "--samples-sweep",
        default="",
        help="comma-separated sample counts: ms of one 640x480 frame at each (Blender only)",
    )
    ap.add_argument(
        "--user-sheet", default=None, help="a user BOP model with its own texture: PNG here"
    )
    args = ap.parse_args()
    out = Path(args.out)
    base = [
        f"scenes={args.scenes}",
        f"frames={args.frames}",
        f"seed={args.seed}",
        "sensor.rgb.enabled=false",
        "sensor.depth.enabled=false",
    ]
    result = {"machine": platform.processor() or platform.machine(), "samples": args.samples}
    roots = {}
    for backend in ("pyrender", "blenderproc"):
        extra = [f"render.backend={backend}"]
        if backend == "blenderproc":
            extra += [f"render.samples={args.samples}", f"render.threads={args.threads}"]
        cfg = load_named(GenerateConfig, args.scene, "scenes", base + extra)
        root = out / backend
        t0 = time.perf_counter()
        stats = generate(cfg, root)
        wall = time.perf_counter() - t0
        ms = [m for st in stats for m in st.render_ms]
        roots[backend] = root
        result[backend] = {
            "render_ms_median": round(float(np.median(ms)), 1) if ms else None,
            "frames": len(ms),
            "wall_s": round(wall, 1),
            **gt_checks(root),
        }
        print(backend, result[backend], flush=True)
        if backend == "blenderproc":
            s = BlenderSettings(args.samples, "none", args.threads)
            result[backend]["index_pass"] = index_agreement(cfg, s)
            print("index pass", result[backend]["index_pass"], flush=True)
    if args.samples_sweep:
        cfg = load_named(GenerateConfig, args.scene, "scenes", base)
        scene, assets = build_scene(cfg, 0, *object_table(cfg))
        sweep = {}
        for n in [int(x) for x in args.samples_sweep.split(",")]:
            with BlenderRenderer(scene.intrinsics, BlenderSettings(n, "none", args.threads)) as b:
                b.set_scene(scene.objects, assets, scene.environment)
                t0 = time.perf_counter()
                b.render(scene.T_world_cams[0])
                sweep[str(n)] = round((time.perf_counter() - t0) * 1e3, 1)
            print("samples", n, sweep[str(n)], "ms", flush=True)
        result["blenderproc"]["ms_by_samples"] = sweep
    labels = {
        "pyrender": "pyrender",
        "blenderproc": f"Cycles (BlenderProc), {args.samples} samples",
    }
    if args.sheet:
        contact_sheet(roots, labels, Path(args.sheet))
        result["sheet"] = args.sheet
    if args.user_sheet:
        models = out / "user_bop" / "models"
        textured_bop_model(models)
        user = {}
        for backend in ("pyrender", "blenderproc"):
            over = [b for b in base if not b.startswith(("scenes=", "frames="))] + [
                "scenes=2",
                "frames=1",
                f"render.backend={backend}",
                f"render.samples={args.samples}",
                f"objects.split=bop:{models}",
                "objects.count=[1, 1]",
                "camera.radius_m=[0.45, 0.55]",
            ]
            cfg = load_named(GenerateConfig, args.scene, "scenes", over)
            user[backend] = out / "user_bop" / backend
            generate(cfg, user[backend])
        contact_sheet(user, labels, Path(args.user_sheet))
        result["user_sheet"] = args.user_sheet
    p, b = result["pyrender"]["render_ms_median"], result["blenderproc"]["render_ms_median"]
    if p and b:
        result["blender_over_pyrender"] = round(b / p, 1)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
