"""Template detector: shapes, box utilities against hand-computed answers, a micro overfit."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from ossid.detection import (
    TemplateDetector,
    box_iou,
    decode_boxes,
    detect,
    detection_loss,
    giou_loss,
    make_targets,
    nms,
)
from ossid.templates import TemplateConfig, render_templates
from sim.render import Renderer
from sim.transforms import look_at, make_T, random_rotation
from sim.types import Intrinsics, SceneObject
from tests.helpers import assert_close, black_environment, box_asset

W, H = 128, 96


@pytest.fixture(autouse=True)
def _private_torch_rng():
    with torch.random.fork_rng():
        torch.manual_seed(0)
        yield


def test_output_shapes_and_types():
    model = TemplateDetector()
    out = model(torch.rand(2, 3, H, W), torch.rand(2, 4, 128, 128))
    assert out["objectness"].shape == (2, H // 16, W // 16)
    assert out["heatmap"].shape == (2, H // 16, W // 16)
    assert out["box_ltrb"].shape == (2, 4, H // 16, W // 16) and (out["box_ltrb"] >= 0).all()
    assert out["mask"].shape == (2, H // 4, W // 4)
    assert all(v.dtype == torch.float32 for v in out.values())


def test_encoded_templates_give_the_same_predictions():
    model = TemplateDetector().eval()
    scene, t = torch.rand(1, 3, H, W), torch.rand(3, 4, 128, 128)
    with torch.no_grad():
        direct = model(scene.expand(3, -1, -1, -1), t)
        f4, f8 = model.scene_features(scene)
        via_code = model.heads(f4, f8, model.encode_templates(t))
    for k in direct:
        assert_close(via_code[k], direct[k], atol=1e-4, what=k)


def test_box_utilities_hand_computed():
    a = torch.tensor([[0.0, 0.0, 10.0, 10.0]])
    b = torch.tensor([[5.0, 0.0, 15.0, 10.0]])
    assert_close(box_iou(a, b), 50 / 150, atol=1e-6, what="iou")
    # GIoU: hull 15 x 10 = 150 = union, so GIoU = IoU
    assert_close(giou_loss(a, b), 1 - 50 / 150, atol=1e-6, what="giou")
    c = torch.tensor([[20.0, 0.0, 30.0, 10.0]])  # disjoint: IoU 0, hull 300, union 200
    assert_close(giou_loss(a, c), 1 - (0 - 100 / 300), atol=1e-6, what="giou disjoint")
    boxes = torch.tensor([[0.0, 0, 10, 10], [1, 1, 10, 10], [50, 50, 60, 60]])
    keep = nms(boxes, torch.tensor([0.9, 0.8, 0.7]), 0.5)
    assert keep.tolist() == [0, 2]
    ltrb = torch.zeros(1, 4, 1, 1)
    ltrb[0, :, 0, 0] = torch.tensor([3.0, 4.0, 5.0, 6.0])
    assert decode_boxes(ltrb)[0, 0, 0].tolist() == [8 - 3, 8 - 4, 8 + 5, 8 + 6]  # cell centre 8, 8


def test_targets_mark_the_centre_cells():
    tg = make_targets(torch.tensor([[40.0, 20.0, 90.0, 60.0]]), H // 16, W // 16)
    pos = tg["positive"][0]
    ys, xs = torch.nonzero(pos, as_tuple=True)
    centres_x, centres_y = (xs + 0.5) * 16, (ys + 0.5) * 16
    assert pos.any() and (centres_x >= 40).all() and (centres_x <= 90).all()
    assert (centres_y >= 20).all() and (centres_y <= 60).all()
    peak = torch.nonzero(tg["heatmap"][0] == tg["heatmap"][0].max())[0]
    assert peak.tolist() == [2, 4]  # the cell nearest the box centre (65, 40)


def test_loss_is_finite_and_differentiable_and_detect_returns_ranked_boxes():
    model = TemplateDetector()
    scenes, t = torch.rand(2, 3, H, W), torch.rand(2, 4, 64, 64)
    boxes = torch.tensor([[20.0, 20.0, 60.0, 50.0], [70.0, 30.0, 110.0, 80.0]])
    masks = torch.zeros(2, H, W)
    masks[0, 20:50, 20:60] = 1
    masks[1, 30:80, 70:110] = 1
    losses = detection_loss(model(scenes, t), boxes, masks)
    assert all(torch.isfinite(v) for v in losses.values())
    losses["total"].backward()
    assert all(
        p.grad is not None and torch.isfinite(p.grad).all()
        for p in model.parameters()
        if p.requires_grad
    )
    d = detect(model, scenes[0], torch.rand(5, 4, 64, 64), top_k=3)
    assert d.boxes.shape == (3, 4) and d.masks.shape == (3, H, W)
    assert (d.scores[:-1] >= d.scores[1:]).all() and ((0 <= d.template) & (d.template < 5)).all()
    # NMS kept boxes overlap each other by at most the threshold
    if len(d.boxes) > 1:
        ious = box_iou(d.boxes[:, None], d.boxes[None])
        assert (ious[~torch.eye(len(d.boxes), dtype=torch.bool)] <= 0.5 + 1e-6).all()


def test_non_finite_loss_is_reported_by_name():
    model = TemplateDetector()
    out = model(torch.rand(1, 3, H, W), torch.rand(1, 4, 64, 64))
    out["heatmap"] = out["heatmap"] * float("nan")
    with pytest.raises(FloatingPointError, match="heatmap"):
        detection_loss(out, torch.tensor([[10.0, 10.0, 40.0, 40.0]]), torch.zeros(1, H, W))


def _micro_dataset(n: int = 6, w: int = 256, h: int = 192):
    """n renders of one box on a plane at random poses: scenes, visible masks, boxes, and the
    box's templates (RGB + mask)."""
    asset = box_asset((0.06, 0.04, 0.09), "test/detector-box")
    f = 240.0
    K = np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1]])
    rng = np.random.default_rng(1)
    scenes, masks, boxes = [], [], []
    with Renderer(Intrinsics(w, h, K)) as r:
        for _ in range(n):
            pose = make_T(random_rotation(rng), [*rng.uniform(-0.12, 0.12, 2), 0.05])
            r.set_scene([SceneObject(asset.name, 1, pose)], [asset], black_environment("plane"))
            out = r.render(look_at([0.0, -0.3, 0.6], [0.0, 0.0, 0.0]))
            m = out.masks_visib[0]
            ys, xs = np.nonzero(m)
            scenes.append(torch.from_numpy(out.rgb.copy()).permute(2, 0, 1).float() / 255)
            masks.append(torch.from_numpy(m))
            boxes.append(
                torch.tensor([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], dtype=torch.float32)
            )
    ts = render_templates(asset, TemplateConfig(n_views=12, n_inplane=1, size=64))
    templates = ts.as_tensor()
    return torch.stack(scenes), torch.stack(masks), torch.stack(boxes), templates


def test_a_few_dozen_steps_on_one_object_learn_to_find_it():
    scenes, masks, boxes, templates = _micro_dataset()
    model = TemplateDetector()
    opt = torch.optim.Adam(model.parameters(), lr=3e-3, amsgrad=True)
    gen = torch.Generator().manual_seed(0)
    losses = []
    for _ in range(60):
        t = templates[torch.randint(len(templates), (len(scenes),), generator=gen)]
        loss = detection_loss(model.train()(scenes, t), boxes, masks)["total"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert np.mean(losses[-5:]) < 0.5 * np.mean(losses[:5]), losses
    dets = [detect(model, s, templates) for s in scenes]
    ious = [float(box_iou(d.boxes[0], b)) for d, b in zip(dets, boxes)]
    assert min(ious) > 0.5, ious
    mask_ious = [
        float((d.masks[0] & m).sum() / (d.masks[0] | m).sum()) for d, m in zip(dets, masks)
    ]
    assert np.median(mask_ious) > 0.5, mask_ious


def test_scaled_inference_returns_boxes_and_masks_in_input_pixels():
    """At scale 0.5 the network runs at half size, but outputs are in the frame's pixels:
    the same model on a frame upsampled 2x gives (about) twice the boxes of scale 1."""
    torch.manual_seed(0)
    model = TemplateDetector().eval()
    smooth = torch.nn.functional.interpolate  # low-frequency scene: resampling is near-exact
    scene = smooth(torch.rand(1, 3, 6, 8), size=(H, W), mode="bilinear", align_corners=False)[0]
    t = torch.rand(4, 4, 64, 64)
    small = detect(model, scene, t, top_k=2)
    big_scene = smooth(scene[None], scale_factor=2, mode="bilinear", align_corners=False)[0]
    big = detect(model, big_scene, t, top_k=2, scale=0.5)
    assert big.masks.shape == (2, 2 * H, 2 * W)
    assert_close(big.boxes[0], 2 * small.boxes[0], atol=12.0)  # boxes span ~50-200 px
    assert_close(big.scores[0], small.scores[0], atol=0.05)


def reference_detect(model, scene, templates, top_k=10, nms_iou=0.5, scale=1.0):
    """The detector as it ran before the one-pass-per-frame change: scene backbone per call,
    heads over all templates, then the heads again on the winners for their masks."""
    import torch.nn.functional as F

    from ossid.detection.model import STRIDE

    code = model.encode_templates(templates)
    H_, W_ = scene.shape[-2:]
    h_in = max(16, round(H_ * scale / STRIDE) * STRIDE)
    w_in = max(16, round(W_ * scale / STRIDE) * STRIDE)
    x = scene[None]
    if (h_in, w_in) != (H_, W_):
        x = F.interpolate(
            x, size=(h_in, w_in), mode="bilinear", align_corners=False, antialias=True
        )
    f4, f8 = model.scene_features(x)
    out = model.heads(f4, f8, code, with_mask=False)
    score, idx = torch.sigmoid(out["objectness"]).max(0)
    bx = decode_boxes(out["box_ltrb"]).gather(0, idx[None, ..., None].expand(1, -1, -1, 4))[0]
    flat = score.flatten()
    top = flat.topk(min(top_k * 4, flat.numel())).indices
    sel = top[nms(bx.reshape(-1, 4)[top], flat[top], nms_iou)[:top_k]]
    chosen = idx.flatten()[sel]
    winners = sorted(set(chosen.tolist()))
    logits = model.heads(f4, f8, code[winners])["mask"]
    full = F.interpolate(logits[:, None], size=(H_, W_), mode="bilinear", align_corners=False)[:, 0]
    row = {w: i for i, w in enumerate(winners)}
    masks = full[[row[t] for t in chosen.tolist()]] > 0
    to_input = torch.tensor([W_ / w_in, H_ / h_in, W_ / w_in, H_ / h_in])
    return bx.reshape(-1, 4)[sel] * to_input, flat[sel], masks, chosen


@pytest.mark.parametrize("scale", [1.0, 0.5])
def test_one_backbone_pass_per_frame_gives_the_per_target_detections(scale):
    from ossid.detection import scene_features

    model = TemplateDetector().eval()
    scene = torch.rand(3, 2 * H, 2 * W)
    objects = [torch.rand(n, 4, 64, 64) for n in (3, 10, 5)]
    with torch.no_grad():
        shared = scene_features(model, scene, scale)  # once for the frame's three objects
        for templates in objects:
            boxes, scores, masks, chosen = reference_detect(model, scene, templates, scale=scale)
            code = model.encode_templates(templates)
            d = detect(model, shared, code, top_k=10)
            assert torch.equal(d.boxes, boxes) and torch.equal(d.scores, scores)
            assert torch.equal(d.template, chosen) and torch.equal(d.masks, masks)
            top1 = detect(model, shared, code, top_k=10, mask_top=1)
            assert torch.equal(top1.boxes, boxes) and torch.equal(top1.masks, masks[:1])
            assert detect(model, shared, code, mask_top=0).masks.shape == (0, 2 * H, 2 * W)


def test_object_detector_reuses_the_frame_features_until_refreshed():
    from ossid.detection import ObjectDetector

    od = ObjectDetector(TemplateDetector().eval(), n_templates=4)
    rgb = (np.random.default_rng(0).random((H, W, 3)) * 255).astype(np.uint8)
    first = od.frame_features(rgb)
    assert od.frame_features(rgb) is first  # the same frame: no second backbone pass
    assert od.frame_features(rgb.copy()) is not first  # another frame array
    od.frame_features(rgb)
    od.refresh()  # weights changed: features are stale
    assert od.frame_features(rgb) is not first


def test_channels_last_layout_gives_the_contiguous_predictions_and_gradients():
    """ObjectDetector runs its model NHWC (torch.channels_last, faster on CPU): the inputs
    follow the weights' layout, and predictions and weight gradients agree with the
    contiguous layout's to float rounding."""
    import copy

    from ossid.detection import ObjectDetector

    nchw = TemplateDetector().train()
    nhwc = copy.deepcopy(nchw)
    assert ObjectDetector(nhwc, n_templates=4).model is nhwc  # converted in place
    assert nchw.layout() == torch.contiguous_format and nhwc.layout() == torch.channels_last
    assert nhwc.stem[0].weight.is_contiguous(memory_format=torch.channels_last)
    scene, t = torch.rand(2, 3, H, W), torch.rand(2, 4, 128, 128)
    outs = []
    for model in (nchw, nhwc):
        out = model(scene, t)
        (out["objectness"].sum() + out["mask"].sum() + out["box_ltrb"].mean()).backward()
        outs.append(out)
        f4, _ = model.scene_features(scene)
        expected = model.layout()
        assert f4.is_contiguous(memory_format=expected)
    for k in outs[0]:
        assert_close(outs[1][k].detach(), outs[0][k].detach(), atol=1e-4, what=k)
    for (name, a), (_, b) in zip(nchw.named_parameters(), nhwc.named_parameters()):
        assert (a.grad is None) == (b.grad is None), name
        if a.grad is None:  # a head outside this loss
            continue
        scale = float(a.grad.abs().max()) + 1e-6
        assert_close(b.grad / scale, a.grad / scale, atol=1e-4, what=name)
