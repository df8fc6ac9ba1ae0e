"""An object's own colours (vertex colours, face colours or a texture of its mesh file),
baked onto the processed (decimated) mesh as a texture atlas, so every renderer and the
templates draw the object as it looks. Meshes without colours keep the procedural
appearance (:func:`sim.textures.object_texture`).

A textured mesh that needs no decimation (and whose uv stay inside [0, 1]: both renderers
clamp) keeps its own uv and image. The bake: the source
mesh's surface is sampled densely with its colour at each sample; each
face of the processed mesh gets a square cell of the atlas holding a right triangle, and
every texel of the cell takes the colour of the nearest surface sample to the point it maps
to (texels off the triangle map to its nearest point, so bilinear filtering at the
triangle's edge reads valid colours).
"""

from __future__ import annotations

import numpy as np
import trimesh

SAMPLES = 400_000  # colour samples on the source surface
ATLAS_MAX_PX = 1024


def _image_rgb(image) -> np.ndarray | None:
    if image is None:
        return None
    arr = np.asarray(image.convert("RGB") if hasattr(image, "convert") else image)
    return arr[..., :3].astype(np.uint8) if arr.ndim == 3 else None


def _material_image_and_colour(material) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(texture (H, W, 3) uint8 or None, uniform colour (3,) uint8 or None) of a trimesh
    material (simple or PBR)."""
    image = getattr(material, "image", None)
    if image is None:
        image = getattr(material, "baseColorTexture", None)
    colour = None
    for attr in ("baseColorFactor", "diffuse", "main_color"):
        c = getattr(material, attr, None)
        if c is not None:
            c = np.asarray(c, np.float64).reshape(-1)[:3]
            colour = (c * 255 if c.max() <= 1.0 else c).round().clip(0, 255).astype(np.uint8)
            break
    return _image_rgb(image), colour


def _textured(mesh: trimesh.Trimesh) -> bool:
    visual = mesh.visual
    if not isinstance(visual, trimesh.visual.TextureVisuals) or visual.uv is None:
        return False
    image, _ = _material_image_and_colour(visual.material)
    return image is not None and len(visual.uv) == len(mesh.vertices)


def has_own_colours(mesh: trimesh.Trimesh) -> bool:
    """Whether the mesh file gave colours: per vertex, per face, a textured material, or a
    material's colour (an OBJ's ``Kd`` without a texture: one colour)."""
    visual = mesh.visual
    if isinstance(visual, trimesh.visual.TextureVisuals):
        return _textured(mesh) or _material_image_and_colour(visual.material)[1] is not None
    return getattr(visual, "kind", None) in ("vertex", "face")


def surface_colour_samples(
    mesh: trimesh.Trimesh, n: int = SAMPLES, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """(points (n, 3), colours (n, 3) uint8) on the mesh surface, coloured by its own
    vertex colours (interpolated), face colours or texture (nearest texel, wrapped uv)."""
    points, face_idx = trimesh.sample.sample_surface(mesh, n, seed=seed)
    tri = mesh.triangles[face_idx]
    bary = trimesh.triangles.points_to_barycentric(tri, points)
    corners = mesh.faces[face_idx]  # (n, 3)
    visual = mesh.visual
    if isinstance(visual, trimesh.visual.TextureVisuals) and not _textured(mesh):
        _, colour = _material_image_and_colour(visual.material)
        return points, np.broadcast_to(colour, (len(points), 3)).copy()
    if isinstance(visual, trimesh.visual.TextureVisuals):
        image, _ = _material_image_and_colour(visual.material)
        uv = np.einsum("nk,nkc->nc", bary, np.asarray(visual.uv, np.float64)[corners])
        h, w = image.shape[:2]
        u, v = np.mod(uv[:, 0], 1.0), np.mod(uv[:, 1], 1.0)
        px = np.clip((u * w).astype(int), 0, w - 1)
        py = np.clip(((1.0 - v) * h).astype(int), 0, h - 1)
        return points, image[py, px]
    if visual.kind == "face":
        return points, np.asarray(visual.face_colors)[face_idx, :3].astype(np.uint8)
    vc = np.asarray(visual.vertex_colors, np.float64)[:, :3]
    colours = np.einsum("nk,nkc->nc", bary, vc[corners])
    return points, colours.round().clip(0, 255).astype(np.uint8)


def bake_atlas(
    vertices: np.ndarray,
    faces: np.ndarray,
    points: np.ndarray,
    colours: np.ndarray,
    max_px: int = ATLAS_MAX_PX,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-corner uv (3F, 2) and a square texture (T, T, 3) uint8 for ``vertices[faces]``,
    coloured from the nearest of ``points`` (``colours``). uv v runs up the image (row 0 is
    v = 1), as :class:`sim.assets.ObjectAsset` expects."""
    from scipy.spatial import cKDTree

    F = len(faces)
    grid = int(np.ceil(np.sqrt(F)))
    cell = int(np.clip(max_px // grid, 3, 32))
    size = grid * cell
    # texel centres of one cell in cell units, and their clamped barycentrics on the
    # triangle (0, 0), (1, 0), (0, 1) inset by half a texel
    inset = 0.5 / cell
    c = (np.arange(cell) + 0.5) / cell
    cu, cv = np.meshgrid(c, c[::-1])  # cv: up the cell, row 0 at its top
    a = (cu - inset) / (1 - 3 * inset)
    b = (cv - inset) / (1 - 3 * inset)
    a, b = np.clip(a, 0, 1), np.clip(b, 0, 1)
    over = a + b > 1
    s = a + b
    a = np.where(over, a / np.where(over, s, 1), a)
    b = np.where(over, b / np.where(over, s, 1), b)
    w0 = 1 - a - b  # (cell, cell)
    tri = np.asarray(vertices, np.float64)[faces]  # (F, 3, 3)
    texel_pts = (
        w0[None, ..., None] * tri[:, None, None, 0]
        + a[None, ..., None] * tri[:, None, None, 1]
        + b[None, ..., None] * tri[:, None, None, 2]
    )  # (F, cell, cell, 3)
    _, nearest = cKDTree(points).query(texel_pts.reshape(-1, 3))
    cells = colours[nearest].reshape(F, cell, cell, 3)
    texture = np.zeros((size, size, 3), np.uint8)
    gy, gx = np.divmod(np.arange(F), grid)
    for f in range(F):  # place each face's cell (F ~ 3000: fast enough, done once per object)
        texture[gy[f] * cell : (gy[f] + 1) * cell, gx[f] * cell : (gx[f] + 1) * cell] = cells[f]
    # uv of the triangle corners: cell origin at its bottom-left, inset by half a texel
    x0 = gx * cell / size
    y_top = gy * cell / size  # from the image top
    lo = inset * cell / size
    span = (1 - 3 * inset) * cell / size
    v_bottom = 1.0 - (y_top + cell / size)
    u_c = np.stack([x0 + lo, x0 + lo + span, x0 + lo], axis=1)
    v_c = np.stack([v_bottom + lo, v_bottom + lo, v_bottom + lo + span], axis=1)
    uv = np.stack([u_c, v_c], axis=-1).reshape(-1, 2)
    return uv, texture


def own_appearance(
    source: trimesh.Trimesh, vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """``(uv (3F, 2), texture)`` from the source mesh's own colours, or None when it has none.
    A textured source that is the processed mesh itself (not decimated: same vertices and
    faces) keeps its own uv and image exactly; otherwise the colours are baked
    (:func:`bake_atlas`)."""
    if not has_own_colours(source):
        return None
    same = (
        len(source.vertices) == len(vertices)
        and np.array_equal(np.asarray(source.faces), faces)
        and np.allclose(source.vertices, vertices)
    )
    if same and _textured(source):
        uv = np.asarray(source.visual.uv, np.float64)[np.asarray(faces)].reshape(-1, 2)
        if uv.min() >= 0.0 and uv.max() <= 1.0:  # the renderers clamp uv; the bake wraps
            image, _ = _material_image_and_colour(source.visual.material)
            return uv, image
    points, colours = surface_colour_samples(source)
    return bake_atlas(vertices, faces, points, colours)
