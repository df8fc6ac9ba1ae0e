"""``ossid analyze``: analyses of finished experiments and runs (:mod:`ossid.analysis`).

    ossid analyze gap-share RESULTS.json [...] [--oracle RESULTS.json ...] [--pool I,J,...]
        [--paired I,J] [--metric det_map50] [--draws 10000]
    ossid analyze paired B.json:CELL A.json:CELL [...] [--variant ossid] [--metric det_map50]
    ossid analyze funnel RUN/ossid-*/records.json DATA [...] [--threshold 0.1] [--score -25]
        [--appearance 0.6] [--support 0.2 --grid-scores -25 -30 --grid-appearances 0.4 0.5]
    ossid analyze presence RUN/ossid-*/records.json DATA [...]
    ossid analyze shift RESULTS.json [--source 0] [--target J] [--metric det_map50] [--plot F]

Each prints a line per figure and a JSON line last.
"""

from __future__ import annotations

import json
from pathlib import Path

# the library (and torch, through its funnel) is imported by each command, so that `ossid`
# starts light; this default is ossid.analysis.N_BOOT_ANALYSIS (a test keeps them equal)
N_BOOT_ANALYSIS = 10_000


def _load(path: str) -> dict:
    try:
        return json.loads(Path(path).read_text())
    except OSError as err:
        raise ValueError(f"{path}: {err.strerror or err}") from err
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not a results.json ({err})") from err


def _indices(text: str, what: str) -> list[int]:
    try:
        out = [int(k) for k in text.split(",")]
    except ValueError:
        raise ValueError(f"{what} {text!r}: cell indices, comma-separated") from None
    return out


def _refuse(args, err: Exception) -> int:
    args.parser.error(str(err))  # exits 2 naming the problem
    return 2


def cmd_gap_share(args) -> int:
    from ossid.analysis import cell_gap_shares, merge_oracle, paired_cells, pooled

    try:
        if args.paired:
            if len(args.results) != 1:
                raise ValueError("--paired compares two cells of one results file")
            results = _load(args.results[0])
            n = len(results["cells"])
            try:
                i, j = _indices(args.paired, "--paired")
                out = paired_cells(results, i, j, args.metric, args.draws)
            except ValueError:
                raise ValueError(
                    f"--paired {args.paired!r}: two cell indices I,J of the {n} cells"
                ) from None
            for name, d in out.items():
                lo, hi = d["ci95"]
                print(
                    f"{name}: cell {j} - cell {i} {d['difference']:+.1f} [{lo:+.1f}, {hi:+.1f}]"
                    f" ({d['streams']} streams)"
                )
            print(json.dumps(out))
            return 0
        files = [_load(f) for f in args.results]
        merge_oracle(files, [_load(p) for p in args.oracle])
        if args.pool:
            out = pooled(files, _indices(args.pool, "--pool"), args.metric, args.draws)
        else:
            rows = cell_gap_shares(files, args.metric, args.draws)
    except KeyError as err:
        return _refuse(args, ValueError(f"the results hold no {err} (cell variants, metric)"))
    except (ValueError, IndexError) as err:
        return _refuse(args, err)
    if args.pool:
        lo, hi = out["difference_ci95"]
        line = (
            f"pooled {out['streams']} streams: ossid - baseline {out['difference']:+.1f}"
            f" [{lo:+.1f}, {hi:+.1f}]"
        )
        if "gap_share" in out:
            g, (lo, hi) = out["gap_share"], out["ci95"]
            line += ", gap share " + ("-" if g is None else f"{g:.1f}% [{lo:.1f}, {hi:.1f}]")
        print(line)
        for k, m in out["means"].items():
            lo, hi = m["ci95"]
            print(f"  {k} {args.metric} {m['mean']:.1f} [{lo:.1f}, {hi:.1f}]")
        labels = out.get("labels")
        if labels and labels["precision"] is not None:
            lo, hi = labels["precision_ci95"]
            w = labels["precision_weighted"]
            weighted = "-" if w is None else f"{w:.1f}%"
            print(
                f"  ossid labels {labels['per_stream']:.0f} a stream, precision"
                f" {labels['precision']:.1f}% [{lo:.1f}, {hi:.1f}] over streams,"
                f" {weighted} weighted by labels;"
                f" {labels['targets']} targets"
            )
        print(json.dumps(out))
        return 0
    for r in rows:
        lo, hi = r["ci95"]
        share = "-" if r["gap_share"] is None else f"{r['gap_share']:.1f}% [{lo:.1f}, {hi:.1f}]"
        print(f"{r['levels']}: gap share {share} ({r['streams']} streams)")
    print(json.dumps([{k: r[k] for k in ("levels", "gap_share", "ci95")} for r in rows]))
    return 0


def cmd_paired(args) -> int:
    from ossid.analysis import pooled_difference

    try:
        res = pooled_difference(args.refs, args.variant, args.metric, args.draws)
    except (ValueError, KeyError, OSError) as err:
        return _refuse(args, err)
    for p in res.pairs:
        print(f"{p.b_ref} - {p.a_ref}: " + ", ".join(f"{v:+.1f}" for v in p.differences))
    lo, hi = res.ci95
    print(
        f"pooled {res.streams} streams: {res.difference:+.1f} [{lo:+.1f}, {hi:+.1f}]"
        f" ({res.up} up, {res.down} down)"
    )
    print(json.dumps(res.to_dict()))
    return 0


def cmd_funnel(args) -> int:
    from dataclasses import replace

    from ossid.analysis import bar_grid, check_record_pairs, funnel, target_rows
    from ossid.online import AcceptConfig

    shipped = AcceptConfig()  # the bars not given: the shipped recipe's
    accept = replace(
        shipped,
        quantity="joint",
        threshold=shipped.threshold if args.threshold is None else args.threshold,
        score_threshold=shipped.score_threshold if args.score is None else args.score,
        colour=shipped.colour if args.appearance is None else args.appearance,
        support=args.support,
        full_frame_threshold=args.full_frame_threshold,
    )
    try:
        pairs = check_record_pairs(args.pairs)
    except ValueError as err:
        return _refuse(args, err)
    rows = []
    for rec, data in pairs:
        rows += target_rows(rec, data)
    out = funnel(rows, accept)
    n = max(out["targets"], 1)
    for k, v in out.items():
        if isinstance(v, int):
            print(f"{k:>15}: {v:5d} ({100.0 * v / n:5.1f}% of targets)")
    print(f"right poses rejected, by filter: {out['rejected_by']}")
    if args.grid_scores and args.grid_appearances:
        out["grid"] = bar_grid(rows, accept, args.grid_scores, args.grid_appearances)
        for g in out["grid"]:
            share = 100.0 * g["right"] / max(g["accepted"], 1)
            print(
                f"score > {g['score']:g}, appearance > {g['appearance']:g}: "
                f"{g['accepted']} accepted, {share:.1f}% right"
            )
    print(json.dumps(out))
    return 0


def cmd_presence(args) -> int:
    from ossid.analysis import check_record_pairs, presence_table, query_rows
    from ossid.online import GroundTruthStore

    try:
        pairs = check_record_pairs(args.pairs)
    except ValueError as err:
        return _refuse(args, err)
    rows = []
    for rec, data in pairs:
        rows += query_rows(json.loads(Path(rec).read_text()), GroundTruthStore(data))
    out = presence_table(rows)
    for p in ("shown", "faint", "absent"):
        e = out[p]
        print(
            f"{p:>7}: {e['queries']:5d} queries, {e['boxes']} boxes (mean score "
            f"{e['mean_score']:.2f}), {e['hits']} hits; own labels {e['own_labels']} "
            f"({e['own_right']} right), carried {e['carried_labels']} ({e['carried_right']} right)"
        )
    print(f"label precision (absent objects' labels wrong): {out['label_precision']:.1f}%")
    print(json.dumps(out))
    return 0


def _iv(x: dict, unit: str = "") -> str:
    if x["value"] is None:
        return "-"
    lo, hi = x["ci95"]
    return f"{x['value']:+.1f}{unit} [{lo:+.1f}, {hi:+.1f}]"


def cmd_shift(args) -> int:
    from ossid.analysis import plot_shift, shift_figures, shift_rows

    try:
        results = _load(args.results)
        if args.target is not None:
            rows = [shift_figures(results, args.source, args.target, args.metric, args.draws)]
        else:
            rows = shift_rows(results, args.source, args.metric, args.draws)
    except KeyError as err:
        return _refuse(args, ValueError(f"the results hold no {err} (cells, variants, metric)"))
    except ValueError as err:
        return _refuse(args, err)
    out = []
    for r in rows:
        d = r.to_dict()
        m = d["means"]
        print(
            f"{r.target_levels} against {r.source_levels} ({r.streams} streams, {r.metric}): "
            f"baseline {m['baseline_source']['value']:.1f} -> {m['baseline_target']['value']:.1f}, "
            f"OSSID {m['ossid_source']['value']:.1f} -> {m['ossid_target']['value']:.1f}"
        )
        print(
            f"  drop {_iv(d['drop'])}; OSSID gain {_iv(d['gain_source'])} (source), "
            f"{_iv(d['gain_target'])} (shifted); recovered {_iv(d['recovered'], '%')}; "
            f"closed {_iv(d['closed'], '%')}; left after OSSID {_iv(d['residual'])}"
        )
        out.append(d)
    if args.plot:
        plot_shift(rows, args.plot)
        print(f"wrote {args.plot}")
    print(json.dumps(out))
    return 0


def add_analyze_commands(sub) -> None:
    a = sub.add_parser("analyze", help="analyses of finished experiments and runs")
    asub = a.add_subparsers(dest="analysis", required=True)

    g = asub.add_parser(
        "gap-share",
        help="the share of the baseline-to-oracle gap OSSID closes, per cell or pooled",
        description="Per cell of each results.json: 100 (OSSID - baseline) / (oracle - "
        "baseline) of the streams' means, 95%% bootstrap interval over the streams (paired).",
    )
    g.add_argument("results", nargs="+", help="an experiment's results.json, repeated")
    g.add_argument("--metric", default="det_map50", help="the metric (det_map50)")
    g.add_argument(
        "--pool",
        help="a cell index per results file: their streams pooled (OSSID - baseline, the "
        "gap share, each variant's mean and OSSID's labels)",
    )
    g.add_argument(
        "--oracle",
        action="append",
        default=[],
        help="results.json of the oracle on the same streams (same seeds), for files "
        "without it; repeatable",
    )
    g.add_argument("--paired", help="I,J: cell J minus cell I of one file, per variant")
    g.add_argument("--draws", type=int, default=N_BOOT_ANALYSIS, help="bootstrap draws")
    g.set_defaults(func=cmd_gap_share, parser=g)

    p = asub.add_parser(
        "paired",
        help="one variant's per-stream difference between recipes on the same streams, pooled",
        description="Each pair B.json:CELL A.json:CELL gives B minus A per stream (matched "
        "by seed); the pairs pooled, with a 95%% bootstrap interval over the streams.",
    )
    p.add_argument("refs", nargs="+", help="B.json:CELL A.json:CELL, repeated")
    p.add_argument("--variant", default="ossid")
    p.add_argument("--metric", default="det_map50")
    p.add_argument("--draws", type=int, default=N_BOOT_ANALYSIS, help="bootstrap draws")
    p.set_defaults(func=cmd_paired, parser=p)

    f = asub.add_parser(
        "funnel",
        help="where OSSID's pseudo-labels are lost (ground truth, for the analysis only)",
        description="Per target of finished runs: found by the top box, posed right, "
        "labelled; the bars that rejected the right poses.",
    )
    f.add_argument("pairs", nargs="+", help="records.json DATA, repeated")
    f.add_argument("--threshold", type=float, help="the confidence bar (default: the recipe's)")
    f.add_argument("--score", type=float, help="the score bar (default: the recipe's)")
    f.add_argument("--appearance", type=float, help="the colour bar (default: the recipe's)")
    f.add_argument(
        "--support", type=float, default=None, help="the support bar (runs made with it)"
    )
    f.add_argument(
        "--full-frame-threshold",
        type=float,
        default=None,
        help="the confidence bar of full-frame searches (default: the confidence bar)",
    )
    f.add_argument("--grid-scores", type=float, nargs="*", default=[])
    f.add_argument("--grid-appearances", type=float, nargs="*", default=[])
    f.set_defaults(func=cmd_funnel, parser=f)

    q = asub.add_parser(
        "presence",
        help="presence errors of runs without a target list (ground truth, for the analysis only)",
        description="Per query of finished runs (targets=inventory or library): the object shown, "
        "barely shown or absent; the top box's score, own and carried labels, right or wrong.",
    )
    q.add_argument("pairs", nargs="+", help="records.json DATA, repeated")
    q.set_defaults(func=cmd_presence, parser=q)

    s = asub.add_parser(
        "shift",
        help="the domain gap between cells: the pretrained detector's drop, OSSID's recovery",
        description="Cells of one results.json on the same streams (a render backend or a "
        "scene shift as the factor): the baseline's drop from the source cell, OSSID's gain in "
        "each, the share of the drop recovered and closed, with 95%% bootstrap intervals.",
    )
    s.add_argument("results", help="an experiment's results.json")
    s.add_argument("--source", type=int, default=0, help="the source cell's index (0)")
    s.add_argument("--target", type=int, help="one shifted cell (default: every other cell)")
    s.add_argument("--metric", default="det_map50", help="the metric (det_map50)")
    s.add_argument("--plot", help="a PNG of the drop against shift strength")
    s.add_argument("--draws", type=int, default=N_BOOT_ANALYSIS, help="bootstrap draws")
    s.set_defaults(func=cmd_shift, parser=s)
