"""The template-conditioned detector: model, losses, inference, weights, augmentation, pretraining."""

from ossid.detection.augment import CropSettings, PhotometricConfig, photometric, random_crop_resize
from ossid.detection.distributed import (
    DistContext,
    free_port,
    launch,
    shard_of_global_batch,
    steps_per_epoch,
)
from ossid.detection.evaluate import evaluate_detector
from ossid.detection.inference import Detections, ObjectDetector, detect
from ossid.detection.losses import detection_loss, focal_loss, make_targets
from ossid.detection.model import (
    STRIDE,
    DetectorConfig,
    TemplateCode,
    TemplateDetector,
    TemplateEncoder,
    box_iou,
    cell_centres,
    decode_boxes,
    giou_loss,
    nms,
)
from ossid.detection.pretrain import (
    LOSS_TERMS,
    PretrainConfig,
    PretrainData,
    Sample,
    check_world,
    checkpoint_path,
    epoch_order,
    initial_model,
    item_generator,
    loss_log_path,
    pretrain,
    shard_losses,
)
from ossid.detection.weights import LoadedDetector, load_detector

__all__ = [
    "CropSettings",
    "Detections",
    "DetectorConfig",
    "DistContext",
    "LOSS_TERMS",
    "LoadedDetector",
    "ObjectDetector",
    "PhotometricConfig",
    "PretrainConfig",
    "PretrainData",
    "STRIDE",
    "Sample",
    "TemplateCode",
    "TemplateDetector",
    "TemplateEncoder",
    "box_iou",
    "cell_centres",
    "check_world",
    "checkpoint_path",
    "decode_boxes",
    "detect",
    "detection_loss",
    "epoch_order",
    "evaluate_detector",
    "focal_loss",
    "free_port",
    "giou_loss",
    "initial_model",
    "item_generator",
    "launch",
    "load_detector",
    "loss_log_path",
    "make_targets",
    "nms",
    "photometric",
    "pretrain",
    "random_crop_resize",
    "shard_losses",
    "shard_of_global_batch",
    "steps_per_epoch",
]
