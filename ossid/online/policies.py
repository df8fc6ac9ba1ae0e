"""The policies of the label pipeline: what each variant does, which detector answers for an
object, where its pose is searched, and when the detector trains.

- :data:`SPECS`: per variant, whether it runs the detector, searches poses, accepts them as
  pseudo-labels, learns online, labels from ground truth (the oracle) or shows its pose's
  projection as its box (ZePHyR-like);
- the **object guard** (``policy.min_object_labels``): an object the current weights have
  trained on fewer labels of is detected by the pretrained weights (its record and its crop),
  so rounds on the stream's other objects do not cost it (:func:`guarded_detector`);
- the **region** (``adapt.crop``, ``policy.warmup_targets``, ``policy.conf_filter``): the
  detector's crop, or the full frame (:func:`searches_full_frame`, :func:`pose_region`);
- **rounds** (``rounds.every``): a round starts at a frame end once enough new labels came
  (:func:`trains_now`): every target of a frame is recorded before any training on it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ossid.online.config import AdaptConfig
from ossid.pose import Region, ossid_crop

__all__ = [
    "SPECS",
    "VariantSpec",
    "crops",
    "searched_full_frame",
    "guarded_detector",
    "READS",
    "pose_region",
    "runs_detector",
    "flatten_settings",
    "settings_read",
    "searches_full_frame",
    "top_box_region",
    "trained_object",
    "trains_now",
]


@dataclass(frozen=True)
class VariantSpec:
    """What a variant does (``variant`` of :class:`AdaptConfig`)."""

    detects: bool = True  # runs the detector (its box is the record's)
    accepts: bool = False  # its poses become pseudo-labels through the filters
    learns: bool = False  # finetunes the detector online
    oracle: bool = False  # labels from the ground truth (a bound, not a method)
    shows_pose: bool = False  # its box is the pose's projected visible mask (no detector)


SPECS = {
    "baseline": VariantSpec(),
    "zephyr": VariantSpec(detects=False, shows_pose=True),
    "ossid": VariantSpec(accepts=True, learns=True),
    "ossid_conf_filter": VariantSpec(accepts=True, learns=True),
    "oracle": VariantSpec(learns=True, oracle=True),
    "transductive": VariantSpec(accepts=True),
}


def searches_full_frame(cfg: AdaptConfig, k: int) -> bool:
    """Whether target ``k``'s pose is searched on the full frame whatever the detector says:
    the ossid variants' warm-up targets, and transductive's labels (the paper's)."""
    if cfg.variant in ("ossid", "ossid_conf_filter"):
        return k < cfg.policy.warmup_targets
    return cfg.variant == "transductive" and cfg.transductive.full_frame


def runs_detector(cfg: AdaptConfig, full_frame: bool) -> bool:
    """Whether the variant runs the detector on this target (transductive skips it where it
    searches the full frame)."""
    return SPECS[cfg.variant].detects and not (cfg.variant == "transductive" and full_frame)


def guarded_detector(cfg: AdaptConfig, trained: dict[int, int], obj_id: int, guard: bool) -> bool:
    """Whether the pretrained weights detect ``obj_id`` (the object guard is on, ``guard``,
    and the current weights trained on fewer than ``policy.min_object_labels`` of its labels;
    ``trained``: object id -> labels trained on)."""
    return guard and trained.get(obj_id, 0) < cfg.policy.min_object_labels


def pose_region(
    cfg: AdaptConfig, dets, top_score: float, shape, full_frame: bool, trained: bool = False
) -> Region | None:
    """The pose search's region from detections ``dets`` (boxes ranked by score) of an image
    of ``shape`` (H, W): the top box and every box scoring >= ``crop.score``, each enlarged
    ``crop.enlarge`` times, at most ``crop.boxes`` of them (``crop.trained_boxes`` where
    ``trained``: the finetuned weights detected an object they trained on); None (the full
    frame) for a full-frame search or, for ``ossid_conf_filter``, when the top box scores at
    or below ``policy.conf_filter``."""
    if not crops(cfg, top_score, full_frame):
        return None
    c = cfg.crop
    cap = c.trained_boxes if trained and c.trained_boxes is not None else c.boxes
    mask = ossid_crop(dets.boxes.numpy(), dets.scores.numpy(), shape, c.score, c.enlarge, cap)
    return Region(mask=mask)


def crops(cfg: AdaptConfig, top_score: float, full_frame: bool) -> bool:
    """Whether a target whose top box scores ``top_score`` is searched in the detector's
    crop: not a full-frame search (``full_frame``: :func:`searches_full_frame`) and, for
    ``ossid_conf_filter``, a top box scoring above ``policy.conf_filter``."""
    passes = cfg.variant != "ossid_conf_filter" or top_score > cfg.policy.conf_filter
    return passes and not full_frame


def searched_full_frame(cfg: AdaptConfig, k: int, top_score: float | None) -> bool:
    """Whether target ``k``'s pose is searched on the whole frame (the full-frame bar
    applies to it), given its top box's score (None: no box, or the detector not run): the
    targets :func:`pose_region` gives no region for. For analyses of finished records."""
    full_frame = searches_full_frame(cfg, k)
    if not runs_detector(cfg, full_frame) or top_score is None:
        return True
    return not crops(cfg, top_score, full_frame)


def top_box_region(cfg: AdaptConfig, dets, shape) -> Region:
    """The region of the top box alone (enlarged ``crop.enlarge`` times): the first search
    of ``crop.cascade``."""
    mask = ossid_crop(
        dets.boxes.numpy(), dets.scores.numpy(), shape, cfg.crop.score, cfg.crop.enlarge, 1
    )
    return Region(mask=mask)


def trained_object(trained: dict[int, int], obj_id: int, pretrained_answers: bool) -> bool:
    """Whether the detector that answers for ``obj_id`` was trained on its labels: the
    finetuned weights answer (not the object guard's pretrained ones) and ``trained`` (object
    id -> labels the current weights trained on) counts at least one."""
    return not pretrained_answers and trained.get(obj_id, 0) > 0


def trains_now(cfg: AdaptConfig, new_labels: int, frame_ends: bool, has_finetuner: bool) -> bool:
    """Whether a round starts after this target: a learning variant with a finetuner, at a
    frame end, with at least ``rounds.every`` labels new since the last round."""
    return (
        has_finetuner
        and SPECS[cfg.variant].learns
        and frame_ends
        and new_labels >= cfg.rounds.every
    )


# the settings each variant reads (top-level fields, sections, or a section's field): its
# resume key hashes these only, so a change to, say, an acceptance bar re-runs OSSID but not
# the baseline or the oracle
LOOP = ("n_templates", "n_inplane", "visib_delta_mm", "seed", "crop")
READS = {
    "baseline": ("n_templates", "n_inplane", "crop"),
    "zephyr": ("visib_delta_mm", "accept.min_px"),
    "ossid": (*LOOP, "accept", "carry", "resolve", "rounds", "policy", "presence"),
    "ossid_conf_filter": (*LOOP, "accept", "carry", "resolve", "rounds", "policy", "presence"),
    "oracle": (*LOOP, "accept.min_px", "rounds", "policy.min_object_labels", "oracle"),
    "transductive": (
        *LOOP,
        "accept",
        "carry",
        "resolve",
        "rounds.lr",
        "rounds.batch",
        "rounds.weight_decay",
        "transductive",
        "presence",
    ),
}


# options added since resume keys were first kept, at the value that behaves as before they
# existed: left out of the key there, so runs cached before them stay valid
NEUTRAL = {
    "crop.trust": None,
    "presence.explore_region": "region",
    "presence.explore_backoff": 1.0,
}


def settings_read(cfg: AdaptConfig, variant: str) -> dict:
    """The ``adapt:`` settings variant ``variant`` reads (:data:`READS`), dotted key ->
    value, less what it cannot read: the carried-label and resolver settings with
    ``carry.frames`` 0 (but ``resolve.own``, which judges the frame's own labels), the
    support margin without the support filter, the pose region for an oracle that searches
    no pose, the presence stage when it is off; plus the acceptance filters for any variant whose
    region cascades (``crop.cascade``)."""
    values = flatten_settings(dataclasses.asdict(cfg))
    wanted = set(READS[variant])
    if not cfg.carry.frames and "carry" in wanted:  # off: only the switch itself is read
        own = {"resolve.own"} if "resolve" in wanted else set()  # (read without carrying)
        wanted = (wanted - {"carry", "resolve"}) | {"carry.frames"} | own
    if variant == "oracle" and not cfg.oracle.pose:
        wanted.discard("crop")
    if cfg.presence.after is None:  # off: nothing of it is read (resume keys as before it)
        wanted.discard("presence")
    if cfg.crop.cascade and "crop" in wanted:  # the cascade stops where a pose is accepted
        wanted.add("accept")
    out = {k: v for k, v in values.items() if any(k == w or k.startswith(w + ".") for w in wanted)}
    for k, neutral in NEUTRAL.items():  # an option at its neutral value changes nothing
        if k in out and out[k] == neutral:
            del out[k]
    if not SPECS[variant].accepts:  # trust counts accepted poses: none, nothing trusted
        out.pop("crop.trust", None)
    if cfg.accept.support is None:
        out.pop("accept.support_margin_m", None)
    return out


def flatten_settings(d: dict, prefix: str = "") -> dict:
    """Nested dict -> dotted key -> value."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten_settings(v, key + "."))
        else:
            out[key] = v
    return out
