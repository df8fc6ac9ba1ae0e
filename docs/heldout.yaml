# The seed registry: every set of streams this project has run recipes on or tuned on, by
# name, with its seeds, the recipes that ran on it (in order), and whether it is still fresh
# for the shipped recipe. The seed-disjointness test reads it. Built from the records at
# commit 862743f (the experiment files scenes/experiments/*.yaml, the recipe files
# scenes/adapt_*.yaml, docs/benchmarks.md, README.md, the result folders docs/experiments/*/
# and their results.json `seeds`, and the closing notes of the stops); those records now live
# in docs/notebook/ (`git show 862743f:PATH` gives the originals).
#
# Rules:
# - Tune on dev seeds only (role: dev). Nothing reported as a result comes from them.
# - A fresh set is declared here (name, seeds, scene, the recipe it will judge) BEFORE it
#   runs, with seeds no set below holds.
# - A set that has judged one recipe is no longer fresh for the next: fresh_for_shipped is
#   true only for a set that no recipe has been run or judged on and that played no part in
#   choosing the shipped recipe. A set the shipped recipe never ran on, but that judged an
#   earlier recipe, is at most "held out for" the shipped recipe, not fresh (its note says so).
#   Dev sets are never fresh.
# - Two sets should not share seeds; where the records do, both are kept, each names the other
#   in `overlaps`, and the notes say why.
#
# Fields:
# - seeds: integers. An experiment's stream k has seed `seed + k` (k < streams), one scene
#   each (scenes=1). A multi-scene dataset made by `ossid generate --seed S --scenes N` holds
#   the one seed S (its scenes are seeded by (S, scene id)); `scene` says which kind.
# - recipes: the `name:` of the recipe files at 862743f (scenes/adapt_*.yaml): bench,
#   dev, demo, coverage, appearance, wide_crop, wide_crop_early, object_guard, colour_bar_05,
#   support_plane, support_wide_bars, support_carried, support_carried_overlap,
#   support_carried_icp. A run of a recipe with one setting changed (a factor level) is listed
#   under that recipe, and the note names the setting. Runs of the baseline/oracle alone count.
# - role: heldout (a held-out check or a controlled experiment's fresh streams), dev (tuning),
#   demo (the demo's streams), bench (the seed-7000 bench).
# - source: the main record of the set; results: its result folders (docs/notebook/experiments/).
shipped_recipe: ossid                 # scenes/recipes/ossid.yaml
shipped_recipe_aliases: [support_carried_icp]   # what scenes/adapt_carried_icp.yaml was at 862743f

sets:
  # ---------------------------------------------------------------- held-out sets of issue 14
  - name: recipe_heldout
    role: heldout
    seeds: [9600, 9601, 9602, 9603, 9604, 9605]
    scene: "ycbv_novel, scenes=1, frames=50 (6 x 50 frames, 5-8 novel objects)"
    recipes: [bench, coverage]
    fresh_for_shipped: false
    source: docs/notebook/experiments/recipe_heldout
    results: [docs/notebook/experiments/recipe_heldout]
    note: "unnumbered first held-out set of issue 14 (session 23, experiment recipe_heldout); with the oracle; the shipped recipe never ran here"

  - name: set1
    role: heldout
    seeds: [9700, 9701, 9702, 9703, 9704, 9705]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [appearance, bench]
    fresh_for_shipped: false
    source: docs/notebook/experiments/appearance_heldout
    results: [docs/notebook/experiments/appearance_heldout]
    note: "held-out set 1 (session 24, experiment appearance_heldout), with zephyr and the oracle; stream 9701 was read to find the failure behind the frame-conflict rule; the shipped recipe never ran here"

  - name: set2
    role: heldout
    seeds: [9800, 9801, 9802, 9803, 9804, 9805]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [appearance]
    fresh_for_shipped: false
    source: docs/notebook/experiments/conflict_heldout
    results: [docs/notebook/experiments/conflict_heldout, docs/notebook/experiments/label_count]
    note: "held-out set 2 (session 24): the appearance recipe with and without the frame-conflict rule (conflict_overlap 0.5), the oracle; then label_count (baseline and the oracle on 10%/30% of the targets, the appearance schedule); the shipped recipe never ran here"

  - name: set3
    role: heldout
    seeds: [9900, 9901, 9902, 9903, 9904, 9905]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [appearance]
    fresh_for_shipped: false
    source: docs/notebook/experiments/round_epochs_heldout
    results: [docs/notebook/experiments/round_epochs_heldout]
    note: "held-out set 3 (session 24, experiment round_epochs_heldout): the appearance recipe with round_epochs 1 and 4, no oracle; the shipped recipe never ran here"

  - name: set4
    role: heldout
    seeds: [10000, 10001, 10002, 10003, 10004, 10005]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [appearance, wide_crop, object_guard, colour_bar_05, support_plane, support_carried, support_carried_overlap, support_carried_icp]
    fresh_for_shipped: false
    source: docs/notebook/experiments/carried_icp_set4
    results: [docs/notebook/experiments/crop_heldout, docs/notebook/experiments/guard_set4, docs/notebook/experiments/colour_bar_set4, docs/notebook/experiments/support_set4, docs/notebook/experiments/carried_set4, docs/notebook/experiments/carried_overlap_set4, docs/notebook/experiments/carried_icp_set4]
    note: "fresh for crop_heldout (session 25: the appearance recipe at crop_score 0.5 and 0.2 = wide_crop, with the oracle and zephyr; the full-frame AR reference of every later recipe); then guard_set4, colour_bar_set4, support_sets, carried_sets, carried_overlap_sets, carried_icp_sets (seed=10000)"

  - name: set5
    role: heldout
    seeds: [10100, 10101, 10102, 10103, 10104, 10105]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [appearance, wide_crop, object_guard, colour_bar_05, support_plane, support_carried, support_carried_overlap, support_carried_icp]
    fresh_for_shipped: false
    source: docs/notebook/experiments/carried_icp_set5
    results: [docs/notebook/experiments/crop_heldout2, docs/notebook/experiments/crop_heldout2_oracle, docs/notebook/experiments/guard_set5, docs/notebook/experiments/colour_bar_set5, docs/notebook/experiments/support_set5, docs/notebook/experiments/carried_set5, docs/notebook/experiments/carried_overlap_set5, docs/notebook/experiments/carried_icp_set5]
    note: "fresh for crop_heldout2 (session 25: appearance at crop_score 0.5 and 0.2 = wide_crop, no oracle; the oracle ran later, crop_heldout2_oracle); then guard_set5, colour_bar_set5, support_sets, carried_sets, carried_overlap_sets, carried_icp_sets (seed=10100)"

  - name: set6
    role: heldout
    seeds: [12300, 12301, 12302, 12303, 12304, 12305]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [wide_crop, wide_crop_early, object_guard, ossid]   # ossid: issue 38 item 5, 2026-12-23, registered before it ran
    fresh_for_shipped: false
    source: docs/notebook/experiments/schedule_heldout
    results: [docs/notebook/experiments/schedule_heldout, docs/notebook/experiments/guard_set6, docs/results/set6/]
    note: "fresh for schedule_heldout (session 29, each schedule with its oracle); its per-object listing was seen while forming the object guard (session 30), so it is not clean for the guard or any recipe holding it (the shipped one does); guard_set4.yaml seed=12300 ran the guard here, reported apart; the shipped recipe never ran here until issue 38 (item 5), registered before it ran: 2026-12-23, commit 1767804, OSSID - baseline +23.0 [+13.7, +32.5], gap share 89.6% [78.7, 116.0], 1742 targets (docs/results/set6/); held out, not fresh"

  - name: set7
    role: heldout
    seeds: [12400, 12401, 12402, 12403, 12404, 12405]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [wide_crop, object_guard, colour_bar_05, support_plane, support_carried, support_carried_overlap, support_carried_icp]
    fresh_for_shipped: false
    source: docs/notebook/experiments/carried_icp_set7
    results: [docs/notebook/experiments/guard_heldout, docs/notebook/experiments/colour_bar_set7, docs/notebook/experiments/support_set7, docs/notebook/experiments/carried_set7, docs/notebook/experiments/carried_overlap_set7, docs/notebook/experiments/carried_icp_set7]
    note: "fresh for guard_heldout (session 30: wide_crop and object_guard, each with its oracle); then colour_bar_set4.yaml, support_sets, carried_sets, carried_overlap_sets, carried_icp_sets with seed=12400"

  - name: set8
    role: heldout
    seeds: [12600, 12601, 12602, 12603, 12604, 12605]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [object_guard, colour_bar_05, support_plane, ossid]   # ossid: issue 38 item 5, 2026-12-23, registered before it ran
    fresh_for_shipped: false
    source: docs/notebook/experiments/coverage_heldout
    results: [docs/notebook/experiments/coverage_heldout, docs/notebook/experiments/support_set8, docs/results/set8/]
    note: "fresh for coverage_heldout (session 31: object_guard and colour_bar_05, each with its oracle); its wrong labels were read to find the support-plane failure (session 32), so it is not held out for the support test or any recipe holding it (the shipped one does); support_sets seed=12600 reported apart; no carried recipe and not the shipped recipe ran here until issue 38 (item 5), registered with set 6 before either ran: finished 2026-12-23, commit 28334f2, OSSID - baseline +30.9 [+28.2, +33.5], gap share 87.5% [73.6, 109.7], precision 93.1%, 1887 targets (docs/results/set8/); held out, not fresh"

  - name: set9
    role: heldout
    seeds: [12700, 12701, 12702, 12703, 12704, 12705]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [colour_bar_05, support_plane, support_carried, support_carried_overlap, support_carried_icp]
    fresh_for_shipped: false
    source: docs/notebook/experiments/carried_icp_set9
    results: [docs/notebook/experiments/colour_bar_set9, docs/notebook/experiments/support_set9, docs/notebook/experiments/carried_set9, docs/notebook/experiments/carried_overlap_set9, docs/notebook/experiments/carried_icp_set9]
    note: "fresh for colour_bar_set9 (with the oracle; started in session 31, stopped unfinished, finished and reported in session 32); then support_sets, carried_sets (with the oracle), carried_overlap_sets, carried_icp_sets with seed=12700"

  - name: set10
    role: heldout
    seeds: [12800, 12801, 12802, 12803, 12804, 12805]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [colour_bar_05, support_plane, support_carried, support_carried_overlap, support_carried_icp]
    fresh_for_shipped: false
    source: docs/notebook/experiments/carried_icp_set10
    results: [docs/notebook/experiments/support_heldout, docs/notebook/experiments/carried_set10, docs/notebook/experiments/carried_overlap_set10, docs/notebook/experiments/carried_icp_set10]
    note: "fresh for support_heldout (session 32: colour_bar_05 and support_plane side by side, each with the oracle); then carried_sets (with the oracle), carried_overlap_sets, carried_icp_sets with seed=12800 into runs/exp_support_heldout"

  - name: set11
    role: heldout
    seeds: [12900, 12901, 12902, 12903, 12904, 12905]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [colour_bar_05, support_plane, support_carried, support_carried_overlap, support_carried_icp]
    fresh_for_shipped: false
    source: docs/notebook/experiments/carried_icp_set11
    results: [docs/notebook/experiments/set11_heldout, docs/notebook/experiments/carried_set11, docs/notebook/experiments/carried_overlap_set11, docs/notebook/experiments/carried_icp_set11]
    note: "fresh for set11_heldout (session 33: colour_bar_05 and support_plane, each with the oracle); label_share (baseline and the oracle on 50-100% of the targets, the support schedule) was started and stopped partway, no result; then carried_sets (with the oracle), carried_overlap_sets, carried_icp_sets with seed=12900"

  - name: set12
    role: heldout
    seeds: [13000, 13001, 13002, 13003, 13004, 13005]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [support_carried_overlap, support_carried_icp]
    fresh_for_shipped: false
    source: docs/notebook/experiments/carried_icp_set12
    results: [docs/notebook/experiments/carried_overlap_set12, docs/notebook/experiments/carried_icp_set12]
    note: "declared fresh before it ran (session 35, carried_overlap_sets seed=13000 with the oracle); then carried_icp_sets seed=13000 (baseline and OSSID)"

  - name: set13
    role: heldout
    seeds: [13100, 13101, 13102, 13103, 13104, 13105]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [support_carried_icp]
    fresh_for_shipped: false
    source: docs/notebook/experiments/carried_icp_set13
    results: [docs/notebook/experiments/carried_icp_set13, docs/results/set13_check]
    note: "declared fresh before it ran (session 36, carried_icp_sets seed=13100 with the oracle); the one set fresh for the shipped recipe of the day (issue 36's `ossid`), now spent on it. Re-run in issue 36 with the same recipe as `ossid` (ossid experiment heldout seed=13100) to check the refactor kept behaviour: identical per-stream figures (docs/results/set13_check); judged no other recipe"

  - name: set14
    role: heldout
    seeds: [13200, 13201, 13202, 13203, 13204, 13205]
    scene: "ycbv_novel, scenes=1, frames=50 (experiment heldout: 6 streams, baseline, OSSID and the oracle)"
    recipes: [ossid]   # issue 37's: the issue-36 recipe with crop.cascade true, chosen on development streams 5800-5802
    fresh_for_shipped: false
    source: scenes/experiments/heldout.yaml
    results: [docs/results/set14/]
    note: "ran 2026-12-23 (commit b008026): OSSID - baseline +19.9 [+11.0, +28.4], gap share 73.1% [57.6, 87.1], 1792 targets; now spent on this recipe. Declared before it ran (issue 37, 2026-12-23): the default seed of the experiment `heldout` (seed 13200, streams 6); no record before it names 13200-13205; it judges the issue-37 `ossid` recipe (the top-box cascade on), and its wall time is the issue's throughput figure. Command: ossid experiment heldout --out runs/set14 --workers 2"

  - name: set15
    role: heldout
    seeds: [13400, 13401, 13402, 13403, 13404, 13405]
    scene: "ycbv_novel, scenes=1, frames=50 (experiment heldout: 6 streams; listed setting baseline, OSSID and the oracle; scene setting baseline, ZePHyR-like full frame, OSSID and the oracle)"
    recipes: [ossid]   # the issue-37 recipe, unchanged, in the listed and the scene target settings
    fresh_for_shipped: false
    source: scenes/experiments/heldout.yaml
    results: [docs/results/set15_scene/, docs/results/set15_listed/]
    note: "declared in issue 37 (the default seed of the experiment `heldout`, seed 13400; no record before it names 13400-13405). Registered for issue 38 (item 4) on 2026-12-23 before it ran: it judges the shipped `ossid` recipe in the scene target setting (targets=scene: every object of the scene's inventory queried in every frame, false positives counted) and, on the same streams, in the listed setting (paired). Commands: ossid experiment heldout --out runs/set15_listed --workers 2 seed=13400; ossid experiment heldout --out runs/set15_scene --workers 2 seed=13400 adapt_overrides=[snapshot_curve=false,adapt.oracle.pose=false,targets=scene] variants=[baseline,zephyr,ossid,oracle] differences=[ossid-baseline,oracle-baseline,ossid-oracle,ossid-zephyr]. Ran 2026-12-23/24 (commit 359617b): scene OSSID - baseline +19.6 [+13.0, +26.3] AP@0.5 with false positives, gap share 70.8% [57.4, 80.9], precision 91.8%, 2000 queries; listed +18.8 [+9.5, +28.3], gap share 73.4%, 1710 targets; now spent on this recipe. Its scene-setting precision, under issue 38's 93%, is what motivated resolve.own: stream 13404 had 39 own labels of object 4, which no frame shows, posed onto objects 11 and 2 (76.5% precise against 95.1% listed; docs/results/set15_scene/presence.txt). The cause was found on set 15's records after it was spent (ossid analyze presence and an offline replay: diagnosis only, nothing chosen on it); the rule was chosen on dev5800 (docs/results/dev_resolve_own) and judged on set 16"

  - name: set16
    role: heldout
    seeds: [13600, 13601, 13602, 13603, 13604, 13605]
    scene: "ycbv_novel, scenes=1, frames=50 (experiment heldout: 6 streams; scene setting baseline, ZePHyR-like full frame, OSSID and the oracle; listed setting baseline, OSSID and the oracle)"
    recipes: [ossid]   # issue 38's: the issue-37 recipe with resolve.own 0.5, chosen on development streams 5800-5802 (scene setting)
    fresh_for_shipped: false
    source: scenes/experiments/heldout.yaml
    results: [docs/results/set16_scene/, docs/results/set16_listed/]
    note: "declared and registered for issue 38 (the precision fix for set 15's scene-setting failure, see set15) on 2026-12-24 before it ran; no record before it names 13600-13605. It judges the shipped `ossid` recipe with resolve.own 0.5 (a frame's own labels judged against each other, the better-scored pose kept), chosen on development seeds 5800-5802 in the scene setting (runs/dev_own: precision 90.5 -> 92.9, mAP@0.5 59.4 -> 63.1; carry.min_visib 0.3 changed nothing and was not adopted), in the scene target setting and, on the same streams, the listed setting (paired). Commands: ossid experiment heldout --out runs/set16_scene --workers 2 seed=13600 adapt_overrides=[snapshot_curve=false,adapt.oracle.pose=false,targets=scene] variants=[baseline,zephyr,ossid,oracle] differences=[ossid-baseline,oracle-baseline,ossid-oracle,ossid-zephyr]; ossid experiment heldout --out runs/set16_listed --workers 2 seed=13600. Ran 2026-12-24 03:00-04:07 (commit a65ed2a): scene OSSID - baseline +23.5 [+14.9, +33.6] AP@0.5 with false positives, gap share 73.1% [58.1, 84.2], precision 95.6% [92.4, 98.6], 2000 queries; listed +21.4 [+11.2, +33.0], gap share 65.9%, precision 96.0%, 1832 targets; now spent on this recipe. Set 16 did not run with resolve.own off, so its 95.6% is the shipped recipe's precision, not the rule's effect (the rule fired on 3 of 6 streams and dropped 42 own labels)"

  # ---------------------------------------------------- controlled experiments of issue 39
  - name: domain_shift
    role: heldout
    seeds: [13700, 13701, 13702]
    scene: "ycbv_novel, scenes=1, frames=30, each stream rendered by pyrender and by Cycles (4 samples, Intel denoiser) (experiment domain_shift: baseline, OSSID and the oracle)"
    recipes: [ossid]   # the shipped recipe (issue 38's, resolve.own 0.5), unchanged
    fresh_for_shipped: false
    source: scenes/experiments/domain_shift.yaml
    results: [docs/results/domain_shift/]
    note: "declared and registered for issue 39 on 2026-12-24 before it ran; no record before it names 13700-13702. The domain gap: the pretrained detector's drop from pyrender to Cycles on the same streams and OSSID's recovery. Command: ossid experiment domain_shift --out runs/domain_shift --workers 2. Ran 2026-12-24 04:06-04:38 (commit 6dbf68a): the pretrained detector pyrender -> Cycles -1.1 [-5.1, +1.7] mAP (no gap), OSSID - baseline on Cycles +11.9 [+10.3, +13.6], precision 85.2%, 617 targets a rendering; brackets over these 3 streams are the range of the 3 streams; its README figure docs/domain_gap.jpg was replaced by domain_gap's at ec9ed34 (git show f54720b:docs/domain_gap.jpg); now spent"

  - name: shift_strength
    role: heldout
    seeds: [13800, 13801, 13802]
    scene: "ycbv_novel and 8 shifted versions of it (lighting, clutter, RGB sensor, object appearance, two strengths each), scenes=1, frames=30 (experiment shift_strength: baseline and OSSID)"
    recipes: [ossid]   # the shipped recipe, unchanged
    fresh_for_shipped: false
    source: scenes/experiments/shift_strength.yaml
    results: [docs/results/shift_strength/]
    note: "declared and registered for issue 39 on 2026-12-24 before it ran; no record before it names 13800-13802. Command: ossid experiment shift_strength --out runs/shift_strength --workers 2. Ran 2026-12-24 05:13-05:19 and 05:43-06:26 (resumed): the pretrained detector's drop at strength 1 / 2, lighting +4.5 / +8.0, clutter +21.8 / +26.9, sensor +0.1 / -1.6, appearance +5.7 / +18.3 mAP; on clutter 1 OSSID closes 41.7% [-8.5, +141.6] of the drop (the issue's share recovered 69.7% [0.7, 184.3]); brackets over these 3 streams are the range of the 3 streams; it chose domain_gap's shift (the only strength-1 drop above 0 in all 3 streams); now spent"

  - name: domain_gap
    role: heldout
    seeds: [13900, 13901, 13902]
    scene: "ycbv_novel, scenes=1, frames=50, each stream three ways: the rasteriser, the rasteriser with table clutter 0.4 (shift_clutter_1), that clutter by Cycles (4 samples, Intel denoiser) (experiment domain_gap: baseline, OSSID and the oracle)"
    recipes: [ossid]   # the shipped recipe, unchanged
    fresh_for_shipped: false
    source: scenes/experiments/domain_gap.yaml
    results: [docs/results/domain_gap/]
    note: "declared and registered for issue 39 on 2026-12-24 before it ran; no record before it names 13900-13902. The shift was chosen from shift_strength (seeds 13800-13802, now spent) by its drop alone: the only milder-strength shift whose drop interval is above 0 (over 3 streams that interval is their range: all three dropped). Command: ossid experiment domain_gap --out runs/domain_gap --workers 2. Ran 2026-12-24 06:27-07:35 (commit d781648, 67.5 min wall with generation): the pretrained detector loses 10.1 [7.4, 14.3] mAP from the rasteriser to Cycles with clutter; OSSID - baseline there +33.6 [+27.2, +43.1] against +29.4 on the source, so OSSID closes 41.5% [-124.6, +111.7] of the drop and stays 5.9 [-1.0, +16.6] below itself on the source (the issue's share recovered, 334% [190, 510], is over 100% because OSSID on Cycles ends above the pretrained detector on the rasteriser); label precision 89.5% [79.3, 100.0]; 934 targets a cell; brackets over these 3 streams are the range of the 3 streams; now spent"

  # ---------------------------------------- controlled experiments of issue 16 (fresh then)
  - name: label_noise
    role: heldout
    seeds: [9100, 9101, 9102, 9103]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [bench]
    fresh_for_shipped: false
    source: docs/notebook/experiments/label_noise
    results: [docs/notebook/experiments/label_noise]
    note: "issue 16: baseline and the oracle with 0-40% of its labels moved to another object (the bench's schedule); no OSSID run; the experiment is kept as scenes/experiments/label_noise.yaml with the same seeds"

  - name: regimes
    role: heldout
    seeds: [9200, 9201, 9202]
    scene: "ycbv_novel and lmo_like, scenes=1, frames=50 (each seed gives one stream of each scene config)"
    recipes: [bench, ossid]   # ossid: issue 38 item 5, registered 2026-12-24 before it ran
    fresh_for_shipped: false
    source: docs/notebook/experiments/regimes
    results: [docs/notebook/experiments/regimes, docs/results/regimes_ossid/]
    note: "issue 16: baseline, zephyr and OSSID (bench recipe) on two scene configs; kept as scenes/experiments/regimes.yaml with the same seeds. Issue 38 (item 5): the shipped `ossid` recipe on the same streams (held out, not fresh: they judged the bench recipe), started 2026-12-24 at commit a0fe178 (docs/results.md names 1636f45; the commits between differ in docs only) with 2 workers (the file says 1, for its time ratios: read those as measured under 2 workers): ossid experiment regimes --out runs/regimes_ossid --workers 2; finished 01:58: OSSID - baseline +29.8 [+10.3, +54.1] (YCB-V-like) and +21.0 [+12.5, +31.7] (LM-O-like; ranges of the 3 streams), docs/results/regimes_ossid/; the recipe was issue 37's (before resolve.own)"

  - name: depth_noise
    role: heldout
    seeds: [9400, 9401, 9402]
    scene: "ycbv_novel, scenes=1, frames=50, sensor.depth.axial_sigma_base_m 0 / 1.2 / 3 / 6 mm"
    recipes: [bench]
    fresh_for_shipped: false
    source: docs/notebook/experiments/depth_noise
    results: [docs/notebook/experiments/depth_noise]
    note: "issue 16: baseline and OSSID (bench recipe) at four depth-noise floors; kept as scenes/experiments/depth_noise.yaml with the same seeds"

  - name: templates
    role: heldout
    seeds: [9500, 9501, 9502]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [bench]
    fresh_for_shipped: false
    source: docs/notebook/experiments/templates
    results: [docs/notebook/experiments/templates]
    note: "issue 16: baseline, OSSID and the oracle (bench recipe) with 10 and 160 detector templates; kept as scenes/experiments/templates.yaml with the same seeds; the records say 'seeds 9100-9503' for issue 16, but no run used 9300-9399 or 9503"

  # ------------------------------------------------------------------------------ the bench
  - name: bench7000
    role: bench
    seeds: [7000]
    scene: "ycbv_novel, one dataset data/bench7000: 6 scenes x 50 frames (ossid generate scenes/ycbv_novel.yaml --out data/bench7000 --seed 7000)"
    recipes: [bench]
    fresh_for_shipped: false
    source: docs/ossid_bench.json
    results: []
    note: "the six-variant bench (Table I analog of issue 14, up to session 21): the bench recipe, also at bar 0.5 (session 20) and heads-only (session 21, which looked at it, so it is no longer untouched); never re-run with a later recipe; the shipped recipe never ran here"

  # ------------------------------------------------------------------------ the demo's streams
  - name: demo8000
    role: demo
    seeds: [8000]
    scene: "ycbv_novel, one dataset: 3 scenes x 30 frames as one stream (ossid generate ... --scenes 3 --frames 30 --seed 8000); also run once at 3 x 50 frames (ossid demo --frames 50, session 21)"
    recipes: [demo, coverage, appearance]
    fresh_for_shipped: false
    source: "docs/notebook/benchmarks.md, 'Held-out bench, session 20', 'The coverage recipe on the demo stream', 'The appearance recipe on the demo stream'"
    results: []
    note: "the old demo stream (scenes/adapt_demo.yaml = the bench recipe, named demo) until session 27"

  - name: demo_first
    role: demo
    seeds: [12000, 12001, 12002, 12003]
    scene: "ycbv_novel, scenes=1, frames=45, objects.count=[2, 4] (4 streams)"
    recipes: [wide_crop]
    fresh_for_shipped: false
    source: docs/notebook/experiments/demo_first_heldout
    results: [docs/notebook/experiments/demo_first_heldout]
    note: "the demo's first held-out run (session 27): wide_crop on the demo's schedule (a round per 16 labels of 64), with zephyr and the oracle"

  - name: demo_4x32
    role: demo
    seeds: [12100, 12101, 12102, 12103]
    scene: "ycbv_novel, scenes=1, frames=32, objects.count=[2, 4] (4 streams)"
    recipes: [wide_crop]
    fresh_for_shipped: false
    source: docs/notebook/experiments/demo_heldout
    results: [docs/notebook/experiments/demo_heldout]
    note: "the shipped demo of session 27 (cut to 32 frames for time, on fresh seeds): wide_crop on the demo's schedule, with zephyr and the oracle"

  - name: demo_5x32
    role: demo
    seeds: [12200, 12201, 12202, 12203, 12204]
    scene: "ycbv_novel, scenes=1, frames=32, objects.count=[2, 4] (5 streams)"
    recipes: [wide_crop]
    fresh_for_shipped: false
    source: docs/notebook/experiments/demo_heldout_5x32
    results: [docs/notebook/experiments/demo_heldout_5x32]
    note: "the demo of session 29 (5 streams): wide_crop on the demo's schedule, with zephyr and the oracle"

  - name: demo_guard
    role: demo
    seeds: [12500, 12501, 12502, 12503, 12504]
    scene: "ycbv_novel, scenes=1, frames=32, objects.count=[3, 5] (5 streams)"
    recipes: [object_guard]
    fresh_for_shipped: false
    source: docs/notebook/experiments/demo_heldout_guard
    results: [docs/notebook/experiments/demo_heldout_guard, docs/results/demo_guard_check]
    note: "the demo (scenes/experiments/demo.yaml, seed 12500) from session 30 to issue 36: object_guard on the demo's schedule, with zephyr and the oracle; re-run in session 36 with the same figures; the shipped recipe never ran here"

  - name: demo_ossid
    role: demo
    seeds: [13300, 13301, 13302, 13303, 13304]
    scene: "ycbv_novel, scenes=1, frames=32, objects.count=[3, 5] (5 streams)"
    recipes: [ossid]
    fresh_for_shipped: false
    source: docs/results/demo_ossid
    results: [docs/results/demo_ossid, docs/results/demo_ossid_f54720b]
    note: "declared in issue 36 before it ran: the demo (baseline, zephyr, ossid, oracle) with the shipped recipe `ossid` on the demo's schedule; no record before named 13300-13304. First run 2026-12-23 at c06e041 (issue 36's recipe): OSSID - pretrained +15.6 [-0.8, +33.2]; now judged, no longer fresh. Re-run on these spent seeds at f54720b (2026-12-24, the shipped recipe with the top-box cascade and resolve.own; a rerun, not a fresh judgment): OSSID - pretrained +17.9 [-0.5, +37.1], precision 95.2%, 655 s (docs/results/demo_ossid_f54720b, the README's table); make demo from a fresh clone at ec9ed34 printed the same figures"

  - name: demo_6x50
    role: demo
    seeds: [14100, 14101, 14102, 14103, 14104, 14105]
    scene: "ycbv_novel, scenes=1, frames=50, objects.count=[3, 5] (6 streams)"
    recipes: [ossid]   # issue 48's shipped `ossid` on the demo's new design (6 x 50 frames, the demo's round schedule)
    fresh_for_shipped: false
    source: scenes/experiments/demo.yaml
    results: [docs/results/demo_6x50, docs/results/demo_6x50_nhwc]
    note: "declared 2026-12-25 (issue 48, item 5) before it ran; no record before it names 14100-14105. The demo (baseline, zephyr, ossid, oracle) at 6 streams x 50 frames of 3-5 objects, the demo's schedule (a round every 16 labels of 64 samples), the shipped `ossid` recipe; its design chosen before any run on it (issue 48 asks for an interval above 0 in about 10 minutes; set 17's 6 x 50 x 3 took 622 s). Ran 2026-12-25 06:38-06:47 (commit 926368f, make demo, nothing else running): OSSID - pretrained +40.8 [+24.6, +57.0] mAP@0.5, labels 98.7% precise, oracle - pretrained +41.6, 1124 targets, 555 s (9 min 28 s with make); now spent. Command: ossid demo (make demo). Rerun on these spent seeds at 882f16b (2026-12-25 09:57-10:04, the detector in the NHWC layout, an arithmetic change; a rerun, not a judgment): OSSID - pretrained +41.4 [+26.8, +56.9], precision 99.0%, 410 s (docs/results/demo_6x50_nhwc, the README's table)"

  - name: set17
    role: heldout
    seeds: [14000, 14001, 14002, 14003, 14004, 14005]
    scene: "ycbv_novel, scenes=1, frames=50 (experiment heldout: 6 streams, listed setting; baseline, OSSID and the oracle)"
    recipes: [ossid]   # issue 48's: the new PPF kernel with table points no reference points, rounds with freeze_at 2 (chosen on dev5820)
    fresh_for_shipped: false
    source: scenes/experiments/heldout.yaml
    results: [docs/results/set17/]
    note: "declared 2026-12-25 (issue 48) before it ran; no record before it names 14000-14005. Ran 2026-12-25 05:51-06:02 (commit 699e76d), 2 workers, nothing else running but a pip install: OSSID - baseline +13.1 [+5.5, +21.7] mAP@0.5, gap share 71.4% [37.8, 98.7], label precision 89.3% [77.3, 98.1] (stream 14004: 61.2%, OSSID - baseline -0.6), 1499 targets; 622 s wall, 877 s of task time; now spent on this recipe. It judges the `ossid` recipe after issue 48's shipped changes (PPF voting: float32 kernel, table-plane points no reference points; rounds: the stem and the stride-4 block frozen). Command: ossid experiment heldout --out runs/set17 --workers 2 seed=14000"

  - name: set18_library
    role: heldout
    seeds: [14200, 14201, 14202, 14203, 14204, 14205]
    scene: "ycbv_novel, scenes=1, frames=50 (experiment heldout: 6 streams) in the library target setting (BOP 2024's: all 21 models queried in every frame, images only); baseline, OSSID and the oracle"
    recipes: [ossid]   # issue 49's: the presence stage on (presence.after 3, explore 4; chosen on dev5830)
    fresh_for_shipped: false
    source: scenes/experiments/heldout.yaml
    results: [docs/results/set18_library/]
    note: "declared 2026-12-25 (issue 49, commit 68457c8) before it ran; no record before it names 14200-14205. Ran 2026-12-25 12:30-12:58 at 68457c8, 2 workers, for about 10 of its 28 minutes beside a test run (its times are disturbed there): OSSID - pretrained detection AP@0.5 with false positives +15.2 [+5.4, +25.8] per stream, +21.3 [+9.9, +33.0] with the streams pooled; pose AR +0.8 [-2.0, +3.6], 6D AP -0.3 [-2.6, +1.9]; labels 75.2% precise [62.3, 86.1]; gap share 59.1% [26.5, 89.6]; inference 3165 against 4831 ms a frame (OSSID / pretrained per stream 0.52-0.84, median 0.61); 488 of 1050 queries a stream skipped, 16 of them of a shown object; 6300 targets; now spent on this recipe. Command: ossid experiment heldout --out runs/set18_library --workers 2 seed=14200 \"adapt_overrides=[snapshot_curve=false, adapt.oracle.pose=false, targets=library]\""

  # ------------------------------------------------------------------------ development seeds
  - name: set19_table1
    role: heldout
    seeds: [14300, 14301, 14302, 14303, 14304, 14305]
    scene: "ycbv_novel and lmo_like (the two regimes), scenes=1, frames=50 (experiment table1: 6 streams a regime) in the library target setting (BOP 2024's: every model of the dataset queried in every frame); the pretrained detector, the full frame at equal sampling on every 10th frame (zephyr_every 10), OSSID, the oracle; and, on the ycbv_novel streams, OSSID in the inventory setting (the all-in time ratio library / inventory)"
    recipes: [ossid]   # issue 49's second pass: the set-18 recipe with presence.explore_backoff 2 and carry.output true (chosen on dev5830)
    fresh_for_shipped: false
    source: scenes/experiments/table1.yaml
    results: [docs/results/set19_table1/]
    note: "declared 2026-12-25 (issue 49, commit after 3ed35aa) before it ran; no record before it names 14300-14305. Ran 2026-12-25 15:17-16:12 at f9facc2, 2 workers, nothing else running; now spent on this recipe. YCB-V-like / LM-O-like, OSSID - pretrained: detection AP@0.5 with false positives +15.8 [+2.5, +34.1] / +16.9 [+12.5, +21.0]; 6D AP +1.1 [-4.0, +6.8] / +3.9 [+1.5, +6.3]; pose AR +1.8 [-4.0, +7.6] / +3.2 [+1.6, +5.0]; labels 74.8% / 78.6% precise; inference OSSID / pretrained median 0.61 / 0.56; full frame / OSSID median 2.89 / 6.90; OSSID all in library / inventory (YCB-V-like) median 1.97; OSSID's pose AR - the same search in the ground-truth box (YCB-V-like) -0.8 [-6.0, +4.0]. References added after it ran, no recipe judged by them: the ground-truth-box pose search on the LM-O-like streams (AR 58.2; OSSID 11.9 below it), and the full frame on every frame of the YCB-V-like streams (runs/set19_zephyr_all, the command in docs/results/set19_table1/commands.sh: 6D AP 35.0, AR 46.3; OSSID above it by +8.4 [+2.4, +14.4] and +9.7 [+3.5, +15.4]). Commands: ossid experiment table1 --out runs/set19_table1 --workers 2 seed=14300; then ossid experiment heldout --out runs/set19_inventory --workers 2 seed=14300 \"adapt_overrides=[snapshot_curve=false, adapt.oracle.pose=false, targets=inventory]\" \"variants=[ossid]\" \"differences=[]\""

  - name: dev5252
    role: dev
    seeds: [5252]
    scene: "ycbv_novel, one dataset data/dev5252: 4 scenes x 50 frames (--scenes 4 --frames 50 --seed 5252)"
    recipes: [dev, bench]
    fresh_for_shipped: false
    source: "docs/notebook/benchmarks.md, 'Adaptation recipe (issue 14)'"
    results: []
    note: "the bench recipe's development streams (sessions 19-21, bench/dev_sweep.sh on scenes/adapt_dev.yaml; the bench recipe's bars and heads-only were chosen here)"

  - name: dev5600
    role: dev
    seeds: [5600, 5601, 5602]
    scene: "ycbv_novel, scenes=1, frames=50"
    recipes: [bench, coverage, appearance, wide_crop]
    fresh_for_shipped: false
    source: docs/notebook/experiments/acceptance
    results: [docs/notebook/experiments/acceptance, docs/notebook/experiments/acceptance_score, docs/notebook/experiments/appearance_dev, docs/notebook/experiments/crop_dev, docs/notebook/experiments/round_epochs]
    note: "sessions 23-25: acceptance and acceptance_score (bench bars), appearance_dev (on coverage), conflict_dev, round_epochs and crop_dev (on appearance; crop_dev chose wide_crop); conflict_dev has no result folder"

  - name: dev5700
    role: dev
    seeds: [5700]
    scene: "ycbv_novel, one dataset: 3 scenes x 30 frames, objects.split=ycbv[0:7] (and ycbv[0::3]), objects.count=[5, 7]"
    recipes: [appearance]
    fresh_for_shipped: false
    source: "docs/notebook/benchmarks.md, 'Demo design probes (development seed 5700; nothing reported)'"
    results: []
    note: "two demo-design probes (session 25) with the appearance recipe at crop score 0.5, baseline, OSSID and the oracle"

  - name: dev5800
    role: dev
    seeds: [5800, 5801, 5802]
    scene: "ycbv_novel, scenes=1, frames=40 (3 x 40 frames, 5-8 novel objects)"
    recipes: [wide_crop, object_guard, colour_bar_05, support_plane, support_wide_bars, support_carried, support_carried_overlap, support_carried_icp, ossid]
    fresh_for_shipped: false
    source: docs/notebook/experiments/propagate_dev_icp
    results: [docs/notebook/experiments/coverage_dev, docs/notebook/experiments/support_dev, docs/notebook/experiments/wide_bars_dev, docs/notebook/experiments/propagate_dev5, docs/notebook/experiments/propagate_dev50, docs/notebook/experiments/propagate_dev50_rerun, docs/notebook/experiments/propagate_dev_agree3, docs/notebook/experiments/propagate_dev_bars50, docs/notebook/experiments/propagate_dev_overlap, docs/notebook/experiments/propagate_dev_icp]
    overlaps: [dev5800_demo]
    note: "where every part of the shipped recipe after the wide crop was chosen (sessions 27-36: the second demo-design probe, gate_dev, the guard in the loop, coverage_dev, support_dev, wide_bars_dev, the carried, overlap and ICP runs); same seed integers as dev5800_demo but other scene overrides, so other streams; scenes/experiments/dev.yaml (issue 36) runs 5800.. at frames=50, a third design on the same seeds; issue 36: `dev` (3 x 50 frames) ran carry.filters false against true here (docs/results/dev_carry_filters); issue 37: crop.boxes, crop.trained_boxes, rounds.samples 64, crop.cascade (chosen here), rounds.mask_crop and rounds.samples 96 (docs/results/dev_pose_region, dev_rounds), and stream 5800 alone for the profiles and timings (docs/results/profile_issue37); issue 38: resolve.own 0.5 (chosen here) and carry.min_visib in the scene setting (docs/results/dev_resolve_own)"

  - name: dev5800_demo
    role: dev
    seeds: [5800, 5801, 5802, 5803]
    scene: "ycbv_novel, scenes=1: 4 x 45 frames of objects.count=[2, 4] (session 27's demo design); also 4 x 30 of [4, 6], 4 x 60 of [1, 2], 4 x 70 of [1, 2] with distractors.count=[4, 6]"
    recipes: [wide_crop, object_guard]
    fresh_for_shipped: false
    source: "docs/notebook/benchmarks.md, 'Demo design, session 27 (development seeds 5800-5803)'"
    results: []
    overlaps: [dev5800]
    note: "demo-design probes, the round gate, seed_noise_dev, a round per 8 labels, fewer objects, and the guard in the loop (session 30); the 4 x 30 probe's seeds are assumed to be demo_dev.yaml's 5800.. (the records give no seed for it); shares 5800-5802 with dev5800 (other scene overrides, other streams)"

  - name: dev5900
    role: dev
    seeds: [5900, 5901, 5902, 5903]
    scene: "ycbv_novel, scenes=1, frames=32, objects.count=[2, 4] and [3, 5] (4 streams)"
    recipes: [wide_crop, object_guard]
    fresh_for_shipped: false
    source: "docs/notebook/benchmarks.md, 'Session 29: a cheaper cold start, the demo on 5 streams, corrective labels'"
    results: []
    note: "session 29: the demo's timing run (demo.yaml with seed 5900, 2-4 objects) and the 3-5-object probe (demo_dev.yaml seed=5900), both wide_crop on the demo's schedule; session 30: the object guard on the 3-5-object streams; issue 48 (2026-12-25): seed 5900 once more as a 2-scene x 6-frame ycbv_novel dataset (`ossid generate ycbv_novel --scenes 2 --frames 6 --seed 5900`), PPF voting in ground-truth boxes (bench/ppf_vote.py, docs/results/ppf_kernel): the table-plane reference margin chosen there"

  - name: dev6100
    role: dev
    seeds: [6100, 6101, 6102, 6103, 6104]
    scene: "ycbv_novel, scenes=1, frames=32, objects.count=[3, 5] (5 streams; the demo's design)"
    recipes: [wide_crop, object_guard, colour_bar_05, support_plane, support_wide_bars]
    fresh_for_shipped: false
    source: docs/notebook/experiments/demo_dev_support
    results: [docs/notebook/experiments/demo_dev_colour_bar, docs/notebook/experiments/demo_dev_support, docs/notebook/experiments/demo_dev_wide_bars]
    note: "the demo's development streams (demo_dev.yaml, sessions 30-33, the demo's schedule); the carried recipes were not run here"

  - name: dev5810
    role: dev
    seeds: [5810]
    scene: "ycbv_novel, one dataset runs/perf/dev5810_500: 1 scene x 500 frames (ossid generate ycbv_novel --out runs/perf/dev5810_500 --scenes 1 --frames 500 --seed 5810)"
    recipes: [ossid]
    fresh_for_shipped: false
    source: "docs/performance.md, 'Issue 37: the goals and where they stand' (the long stream)"
    results: [docs/results/profile_issue37, docs/results/issue48_memory]
    note: "issue 37 (2026-12-23): issue 37's `ossid` on one 500-frame stream for growth and memory (bench/long_stream.py; long_stream.json); a speed measurement, nothing chosen on it. Issue 48 (2026-12-25): the same for memory, default, MALLOC_ARENA_MAX=2 and a trim after every round (docs/results/issue48_memory/); nothing shipped"

  - name: dev5820
    role: dev
    seeds: [5820, 5821, 5822, 5823, 5824, 5825]
    scene: "ycbv_novel, scenes=1, frames=50 (scenes/experiments/dev.yaml with seed=5820 streams=6)"
    recipes: [ossid]
    fresh_for_shipped: false
    source: "docs/results.md, 'Development-stream ablations since the notebook' (issue 48)"
    results: [docs/results/dev_cheap_rounds]
    note: "issue 48 (2026-12-25): cheap finetune rounds against the shipped rounds, baseline and OSSID: ossid_cheap (160-px label windows, one whole frame a batch, freeze_at 2; its first run had the pose code changing under it), then ossid_freeze2 and ossid_window apart on the committed PPF kernel; its first two streams (5820-5821) also timed issue 48 before (b473e50) against after, 2 and 1 workers (docs/results/issue48_speed/)"

  - name: dev5840
    role: dev
    seeds: [5840, 5841, 5842, 5843, 5844, 5845]
    scene: "ycbv_novel and lmo_like, scenes=1, frames=50, library target setting (scenes/experiments/table1.yaml's default seeds)"
    recipes: []
    fresh_for_shipped: false
    source: scenes/experiments/table1.yaml
    results: []
    note: "issue 49 (2026-12-25): the default seeds of the experiment table1, for trying it out; development only, nothing reported from them"

  - name: dev5830
    role: dev
    seeds: [5830, 5831, 5832, 5833, 5834, 5835]
    scene: "ycbv_novel, scenes=1, frames=20, library target setting (scenes/experiments/dev.yaml with seed=5830 streams=6 and targets=library)"
    recipes: [ossid]
    fresh_for_shipped: false
    source: "docs/results.md, 'Development-stream ablations since the notebook' (the presence stage)"
    results: [docs/results/issue49_presence_dev]
    note: "issue 49 (2026-12-25): the presence stage chosen here (adapt.presence.after null, 3, 6); the signals of presence measured on its records (the detector's top-box score against the pose's)"

  # ------------------------------------------------- component development data (no recipe loop)
  - name: dev2000
    role: dev
    seeds: [2000]
    scene: "ycbv_novel's own default, one dataset data/ycbv_novel: 6 scenes x 50 frames (ossid generate scenes/ycbv_novel.yaml --out data/ycbv_novel)"
    recipes: [bench]
    fresh_for_shipped: false
    source: "docs/notebook/benchmarks.md, 'OSSID online adaptation (issue 5)'"
    results: []
    note: "issue 5's first OSSID run (an early scenes/adapt_bench.yaml: confidence 0.477, lr 1e-4) and the pose and timing benches; nothing tuned on it but the ICP trial; lmo_like's default seed is 2000 too"

  - name: dev2100
    role: dev
    seeds: [2100]
    scene: "ycbv_novel, one dataset data/novel_det: 4 scenes x 25 frames (--scenes 4 --frames 25 --seed 2100)"
    recipes: []
    fresh_for_shipped: false
    source: "docs/notebook/benchmarks.md, 'Detector (issue 3)' and 'Pose estimation (issue 4)'"
    results: []
    note: "the detector's novel-object evaluation stream and the pose-crop speedup bench (docs/pose_crop_speedup.json); nothing tuned on it but the ICP trial (reported as a trial)"

  - name: calib2600
    role: dev
    seeds: [2600]
    scene: "pretrain objects with 0-2 distractors, YCB-V camera, 10 scenes x 6 frames (data/calib_distract_2600)"
    recipes: []
    fresh_for_shipped: false
    source: "docs/notebook/benchmarks.md, 'Calibration with distractors and a margin'"
    results: [docs/results/calib_cycles]
    note: "the scorer's calibration data: its bars (weights/scorer_pretrain.json) were chosen here. Issue 39 (item 4, 2026-12-24): 5 scenes x 6 frames of seed 2600 (the overrides of docs/results/calib_cycles/commands.sh) rendered by the rasteriser and by Cycles, bars calibrated on each and checked on the other; none shipped"

  - name: calib2700
    role: dev
    seeds: [2700]
    scene: "pretrain objects with 0-2 distractors, YCB-V camera, 10 scenes x 6 frames (data/calib_distract_2700)"
    recipes: []
    fresh_for_shipped: false
    source: "docs/notebook/benchmarks.md, 'Calibration with distractors and a margin'"
    results: []
    note: "the scorer calibration's check data (calibrate-scorer --check-data); pretrain objects, not novel streams"
