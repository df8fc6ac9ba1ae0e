"""Data-parallel pretraining (torch.distributed, gloo on the CPU): 2 processes give the
gradients and the weights of 1 process on the same global batches."""

from __future__ import annotations

import os
from dataclasses import replace

import pytest
import torch

from ossid.detection import (
    DistContext,
    PretrainData,
    checkpoint_path,
    epoch_order,
    initial_model,
    launch,
    pretrain,
    shard_losses,
    shard_of_global_batch,
    steps_per_epoch,
)
from tests import test_pretrain
from tests.helpers import assert_close

CFG = replace(test_pretrain.CFG, batch=4)  # a global batch of 4: 2 items per process


@pytest.fixture(scope="module")
def micro(tmp_path_factory):
    root = test_pretrain.micro_pretrain_dataset(tmp_path_factory.mktemp("ddp"), frames=4)
    data = PretrainData(root, "train_pbr", CFG)  # renders and caches the templates
    assert len(data) >= 6, "enough samples for two global batches"
    return root, data


def test_shards_are_what_torch_distributed_sampler_deals():
    n, batch, world = 12, 4, 2
    order = torch.randperm(n, generator=torch.Generator().manual_seed(3)).tolist()
    for rank in range(world):
        sampler = torch.utils.data.DistributedSampler(
            list(range(n)), num_replicas=world, rank=rank, shuffle=False
        )
        dealt = [order[i] for i in sampler]
        local = batch // world
        expected = [dealt[s * local : (s + 1) * local] for s in range(n // batch)]
        ours = [
            [i for _, i in shard_of_global_batch(order[s * batch : (s + 1) * batch], world, rank)]
            for s in range(n // batch)
        ]
        assert ours == expected


def test_a_last_batch_too_small_to_share_is_skipped():
    assert steps_per_epoch(10, 4, 1) == 3  # 4 + 4 + 2
    assert steps_per_epoch(10, 4, 2) == 3  # the last 2 give each process one
    assert steps_per_epoch(9, 4, 2) == 2  # one left over: skipped
    assert steps_per_epoch(9, 4, 1) == 3


def _gradients_worker(ctx: DistContext, root: str, out: str) -> None:
    """Gradients of the first global batch, as the pretraining loop computes them."""
    from torch.nn.parallel import DistributedDataParallel

    data = PretrainData(root, "train_pbr", CFG)
    model = initial_model(CFG)
    net = DistributedDataParallel(model) if ctx.distributed else model
    losses = shard_losses(net, data, CFG, 0, 0, epoch_order(CFG, len(data), 0), ctx)
    (losses["total"] * ctx.world).backward()
    total = ctx.all_reduce_sum(losses["total"].detach())
    if ctx.is_main:
        grads = {k: p.grad.clone() for k, p in model.named_parameters() if p.grad is not None}
        torch.save({"grads": grads, "loss": total, "share": losses["total"].detach()}, out)


def test_two_gloo_processes_average_the_gradients_of_one_global_batch(micro, tmp_path):
    root, _ = micro
    launch(1, _gradients_worker, str(root), str(tmp_path / "one.pt"))
    launch(2, _gradients_worker, str(root), str(tmp_path / "two.pt"))
    one, two = (torch.load(tmp_path / f, weights_only=True) for f in ("one.pt", "two.pt"))
    assert_close(float(two["loss"]), float(one["loss"]), atol=1e-5, what="global-batch loss")
    assert float(one["share"]) == float(one["loss"])
    assert 0 < float(two["share"]) < 0.9 * float(two["loss"]), "rank 0 took only its share"
    assert one["grads"].keys() == two["grads"].keys() and len(one["grads"]) > 10
    scale = max(float(g.abs().max()) for g in one["grads"].values())
    assert scale > 0
    for k, g in one["grads"].items():
        assert_close(two["grads"][k].numpy(), g.numpy(), atol=1e-5 * scale, what=f"grad {k}")


def _pretrain_worker(ctx: DistContext, root: str, out: str, stop_after_epoch, cfg=CFG) -> None:
    data = PretrainData(root, "train_pbr", cfg)
    pretrain(data, out, cfg, stop_after_epoch=stop_after_epoch, ctx=ctx)


def test_two_process_pretraining_gives_the_weights_of_one_and_resumes(micro, tmp_path):
    root, data = micro
    one = tmp_path / "one" / "w.pt"
    # the reference with the thread count each of the 2 processes gets (float summation order
    # differs with the thread count, and Adam turns that noise into ~lr steps on tiny gradients)
    threads = torch.get_num_threads()
    torch.set_num_threads(max(1, (os.cpu_count() or 1) // 2))
    try:
        history_one = pretrain(data, one, CFG)
    finally:
        torch.set_num_threads(threads)
    # 2 processes for the first epoch ("killed" after it), resumed by 2 processes: rank 0
    # reads the checkpoint and sends it to rank 1
    two = tmp_path / "two" / "w.pt"
    launch(2, _pretrain_worker, str(root), str(two), 0)
    assert checkpoint_path(two).exists() and not two.exists()
    assert sorted(p.name for p in two.parent.iterdir()) == ["w.pt.ckpt", "w.pt.losses.jsonl"], (
        "only rank 0 writes, and only its files"
    )
    launch(2, _pretrain_worker, str(root), str(two), None)
    history_two = torch.load(two, weights_only=True)["history"]
    assert [h["processes"] for h in history_two] == [2, 2]
    assert_close(
        [h["total"] for h in history_two],
        [h["total"] for h in history_one],
        atol=2e-5,
        what="epoch losses",
    )
    a = torch.load(one, weights_only=True)["model"]
    b = torch.load(two, weights_only=True)["model"]
    diff = torch.cat([(a[k].float() - b[k].float()).abs().flatten() for k in a])
    # Float noise, measured: median 2e-8, 99.9th percentile 3e-5 (lr 2e-3), a few elements
    # whose tiny gradients flipped sign in Adam ~1 lr. A real difference in data or gradient
    # averaging moves most weights by ~lr.
    p999 = float(diff.kthvalue(int(0.999 * diff.numel())).values)
    assert p999 < 0.05 * CFG.lr, f"99.9th percentile weight difference {p999:g}"
    moved = float((diff > 0.5 * CFG.lr).float().mean())
    assert moved < 1e-3, f"{moved:.2%} of the weights differ by over lr / 2"


def test_loss_shares_with_global_counts_add_up_to_the_batch_loss():
    from ossid.detection import detection_loss

    g = torch.Generator().manual_seed(0)
    B, h, w = 4, 6, 8
    out = {
        "objectness": torch.randn(B, h, w, generator=g),
        "heatmap": torch.rand(B, h, w, generator=g),
        "box_ltrb": torch.rand(B, 4, h, w, generator=g) * 20,
        "mask": torch.randn(B, h * 4, w * 4, generator=g),
    }
    boxes = torch.tensor([[10.0, 10, 20, 18], [30, 20, 40, 30], [0, 0, 90, 70], [20, 10, 120, 90]])
    masks = torch.zeros(B, 96, 128)
    for i, (x0, y0, x1, y1) in enumerate(boxes.int().tolist()):
        masks[i, y0:y1, x0:x1] = 1
    whole = detection_loss(out, boxes, masks)
    shards = [[0, 1], [2, 3]]  # small objects, large ones
    counts = []
    for sh in shards:  # each shard's batch-wide counts, as the all-reduce would collect them
        detection_loss(
            {k: v[sh] for k, v in out.items()},
            boxes[sh],
            masks[sh],
            lambda c: counts.append(c) or c,
        )
    total = counts[0] + counts[1]
    parts = [
        detection_loss({k: v[sh] for k, v in out.items()}, boxes[sh], masks[sh], lambda c: total)
        for sh in shards
    ]
    for k in whole:
        assert_close(float(parts[0][k] + parts[1][k]), float(whole[k]), atol=1e-5, what=k)
    # the naive DDP loss (each shard normalised by its own counts) is not the batch loss
    naive = [
        detection_loss({k: v[sh] for k, v in out.items()}, boxes[sh], masks[sh]) for sh in shards
    ]
    assert abs(float(naive[0]["total"] + naive[1]["total"]) / 2 - float(whole["total"])) > 1e-3


def test_cli_nproc_and_torchrun_train_the_same_weights(micro, tmp_path):
    """`--nproc 2` (spawned on this machine) and the README's torchrun invocation."""
    import subprocess
    import sys

    root, _ = micro
    args = ["pretrain-detector", "--data", str(root), "--epochs", "1", "--batch", "4"]
    args += ["--width", "128", "--height", "96", "--views", "8"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    spawned = tmp_path / "spawned.pt"
    subprocess.run(
        [sys.executable, "-m", "ossid.cli", *args, "--out", str(spawned), "--nproc", "2"],
        check=True,
        env=env,
        capture_output=True,
    )
    torchrun = tmp_path / "torchrun.pt"
    launcher = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node=2"]
    subprocess.run(
        [*launcher, "-m", "ossid.cli", *args, "--out", str(torchrun)],
        check=True,
        env=env,
        capture_output=True,
    )
    a, b = (torch.load(p, weights_only=True) for p in (spawned, torchrun))
    assert [h["processes"] for h in a["history"]] == [h["processes"] for h in b["history"]] == [2]
    for k in a["model"]:
        assert torch.equal(a["model"][k], b["model"][k]), k


def test_a_checkpoint_of_other_settings_stops_every_process(micro, tmp_path):
    root, data = micro
    out = tmp_path / "w.pt"
    pretrain(data, out, CFG, stop_after_epoch=0)
    other = replace(CFG, lr=CFG.lr / 2)
    # rank 0 finds the mismatch and sends it: both processes raise, none waits forever
    with pytest.raises(Exception, match="other settings"):
        launch(2, _pretrain_worker, str(root), str(out), None, other)


def test_a_batch_or_dataset_too_small_for_the_processes_is_refused(micro, tmp_path, capsys):
    from ossid.cli import main
    from ossid.detection import check_world

    with pytest.raises(ValueError, match="smaller than the 4 processes"):
        check_world(2, 100, 4)
    with pytest.raises(ValueError, match="3 samples"):
        check_world(8, 3, 4)
    check_world(8, 4, 4)
    root, _ = micro
    rc = main(
        ["pretrain-detector", "--data", str(root), "--out", str(tmp_path / "w.pt")]
        + ["--nproc", "2", "--batch", "1"]
    )
    assert rc == 2 and "'--batch'" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
