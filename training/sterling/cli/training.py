"""Subcommands that learn and export: `train`, `evaluate`, then cluster -> rank -> fit-utility -> export
(sterling.pipeline's steps), and the cost baselines' `train-cost`."""
import argparse
import dataclasses
import logging
import os

from .. import pipeline
from ..config import SEED_RANGE, training_section
from ..io import check_output_file
from ..pipeline import ClusterConfig, UtilityConfig
from .common import count, from_config, parse_seeds, positive, seed_arg

log = logging.getLogger("sterling")


def add_train(sub):
    t = sub.add_parser("train", help="train STERLING (or a self-supervised baseline) on shards",
                       description="Visual encoder + IPT encoder + projector with the VICReg-based STERLING "
                                   "objective (paper Eq. 1). A checkpoint after every epoch; --resume continues.")
    t.add_argument("data", nargs="+", help="training shards or folders of shards")
    t.add_argument("--val", nargs="+", help="validation shards (for the validation loss curve)")
    t.add_argument("--out", required=True, help="run folder")
    t.add_argument("--config", help="training YAML (default config/training.yaml), section train")
    t.add_argument("--objective", choices=["vi+mm", "vi", "mm"],
                   help="STERLING's objective: viewpoint invariance + multi-modal correlation, or one of them "
                        "(default train.objective: vi+mm)")
    t.add_argument("--method", choices=["sterling", "rae", "ser", "random"],
                   help="STERLING or a self-supervised baseline (default train.method: sterling)")
    t.add_argument("--epochs", type=count(0), help="passes over the shards, >= 0 (default train.epochs: 50)")
    t.add_argument("--batch-size", dest="batch_size", type=count(4),
                   help="samples per step (global under torchrun), >= 4 (default train.batch_size: 128)")
    t.add_argument("--lr", type=positive, help="learning rate, > 0 (default train.lr: 3e-4)")
    t.add_argument("--seed", type=seed_arg, help=f"random seed, in {SEED_RANGE} (default train.seed: 0)")
    t.add_argument("--device", choices=["auto", "cpu", "cuda"],
                   help="auto: CUDA when present, else CPU (default train.device: auto)")
    t.add_argument("--threads", type=count(0), help="torch intra-op threads, 0 = all cores or OMP_NUM_THREADS (default train.threads: 0)")
    t.add_argument("--no-augment", dest="augment", action="store_false", default=None,
                   help="train without augmentations")
    t.add_argument("--photometric-exposure", dest="photometric_exposure", type=float,
                   help="std of a log-exposure gain per view (lighting augmentation; 0 = off, the default)")
    t.add_argument("--photometric-white-balance", dest="photometric_white_balance", type=float,
                   help="std of a per-channel gain per view (lighting augmentation; 0 = off, the default)")
    t.add_argument("--resume", action="store_true", help="continue from the run folder's checkpoint")
    t.set_defaults(func=cmd_train)


def cmd_train(args):
    from ..train import TrainConfig, train

    cfg = from_config(args, "train", TrainConfig.from_dict,
                      ("objective", "method", "epochs", "batch_size", "seed", "lr", "device", "threads", "augment",
                       "photometric_exposure", "photometric_white_balance"))
    out = train(args.data, args.out, cfg, resume=args.resume, val_paths=args.val)
    log.info("train: wrote %s", out)
    return 0


def add_evaluate(sub):
    ev = sub.add_parser("evaluate", help="unsupervised classification study: STERLING vs ablations and baselines",
                        description="Trains (or reuses, in OUT/runs) every method on the training shards, then "
                                    "k-means on the validation encodings, accuracy after Hungarian matching; writes "
                                    "evaluate.md, evaluate.csv and tsne.png.")
    ev.add_argument("--train", nargs="+", required=True, help="training shards or folders")
    ev.add_argument("--val", nargs="+", required=True, help="validation shards or folders (with ground truth)")
    ev.add_argument("--out", required=True, help="output folder (runs/, evaluate.md, evaluate.csv, tsne.png)")
    ev.add_argument("--config", help="training YAML (default config/training.yaml), section train")
    ev.add_argument("--methods", help="comma-separated subset of sterling,vi,mm,rae,ser,random")
    ev.add_argument("--epochs", type=count(0), help="training epochs of each method, >= 0 (default train.epochs: 50)")
    ev.add_argument("--batch-size", dest="batch_size", type=count(4), help="samples per step, >= 4 (default train.batch_size: 128)")
    ev.add_argument("--seed", type=seed_arg, default=0, help="training and clustering seed of a single run (default 0)")
    ev.add_argument("--seeds", help="comma-separated seeds, e.g. 0,1,2: one run per seed in OUT/seed<N> and a "
                                    "summary (mean +- sd, range, ranks) in OUT/evaluate.md")
    ev.add_argument("--no-tsne", action="store_true", help="skip the t-SNE picture (the slowest part of the report)")
    ev.set_defaults(func=cmd_evaluate)


def cmd_evaluate(args):
    from ..evaluate import METHODS, evaluate, evaluate_seeds

    _, sec = training_section(args.config, "train")
    if args.epochs is not None:
        sec["epochs"] = args.epochs
    if args.batch_size is not None:
        sec["batch_size"] = args.batch_size
    methods = [m.strip() for m in args.methods.split(",")] if args.methods else list(METHODS)
    if len(set(methods)) != len(methods):  # rows, ranks and run folders are keyed by the method's name
        raise ValueError(f"--methods lists a method twice: {args.methods!r}")
    if args.seeds:
        seeds = parse_seeds(args.seeds, keep_order=True)
        if seeds is None:
            raise ValueError(f"--seeds expects distinct seeds, comma-separated integers in {SEED_RANGE}, got {args.seeds!r}")
        rows = evaluate_seeds(args.train, args.val, args.out, methods, sec, seeds, tsne=not args.no_tsne)
    else:
        rows = evaluate(args.train, args.val, args.out, methods, sec, seed=args.seed, tsne=not args.no_tsne)
    print(open(os.path.join(args.out, "evaluate.md")).read())
    return 0 if rows else 1


def add_cluster(sub):
    c = sub.add_parser("cluster", help="k-means on the learned features (k by silhouette) + example grids",
                       description="Clusters the training patches' features for k = 2..k_max, picks k by "
                                   "silhouette score, writes clusters.yaml and one PNG grid per cluster.")
    c.add_argument("--model", required=True, help="a run's model.pt")
    c.add_argument("--data", nargs="+", required=True, help="training shards or folders")
    c.add_argument("--out", required=True, help="output folder")
    c.add_argument("--k-max", dest="k_max", type=k_max_option,
                   help="largest k tried, >= 2 (default: cluster.k_max of the training YAML, 19; 0 = that default)")
    c.add_argument("--config", help="training YAML (default config/training.yaml), section cluster")
    c.set_defaults(func=cmd_cluster)


def k_max_option(text):
    """argparse type of --k-max: 0 (the config's k_max, as it always has been) or an integer >= 2."""
    v = count(0)(text)
    if v == 1:
        raise argparse.ArgumentTypeError("must be 0 (the config's k_max) or at least 2, got 1")
    return v


def cmd_cluster(args):
    # --k-max 0 means the config's k_max, as it always has.
    res = pipeline.cluster(args.model, args.data, args.out, ClusterConfig.load(args.config, k_max=args.k_max or None))
    print(f"k = {res['k']} clusters (silhouette {res['silhouette']:.3f}); grids: {args.out}/cluster_*.png, "
          f"{args.out}/clusters.png; t-SNE: {args.out}/tsne.png")
    return 0


def add_rank(sub):
    r = sub.add_parser("rank", help="the operator ranks the clusters (web page on 127.0.0.1, or --order)",
                       description="Without --order, serves a page on 127.0.0.1 that shows each cluster's examples "
                                   "and saves the ranking (ties allowed) to preferences.yaml.")
    r.add_argument("--clusters", required=True, help="clusters.yaml or its folder")
    how = r.add_mutually_exclusive_group()
    how.add_argument("--order", help='e.g. "2>0=3>1": 2 preferred over 0 and 3 (tied), over 1')
    how.add_argument("--order-terrains", dest="order_terrains",
                     help='simulated operator: rank clusters by their true majority terrain, e.g. "cement_sidewalk>grass>bush"')
    r.add_argument("--port", type=count(0, 65535), default=0, help="web page port on 127.0.0.1, in [0, 65535] (0 = any free port)")
    r.add_argument("--out", help="preferences YAML (default: next to clusters.yaml)")
    r.set_defaults(func=cmd_rank)


def cmd_rank(args):
    from ..rank import RankError

    if args.out:
        check_output_file(args.out)
    try:
        out, data = pipeline.rank(args.clusters, args.out, order=args.order, order_terrains=args.order_terrains,
                                  port=args.port)
    except RankError as exc:
        log.error("rank: %s", exc)
        return 2
    print(f"saved {out}: {data['order']}")
    return 0


def add_fit_utility(sub):
    u = sub.add_parser(
        "fit-utility", help="fit the cost head to the operator's ranking (default: rank regression, costs in [0, 1])",
        description="Fits a cost head on the frozen features of --model: `rank` (default, the authors' code): a "
                    "2-layer MLP regressed to each tier's linear cost i/(n-1) on two viewpoints per sample, plus a "
                    "viewpoint-agreement term, tier-balanced; `paper`: the paper's utility u >= 0 with cost exp(-u) "
                    "(margin ranking loss), calibrated through the tier means onto i/(n-1). Prints the held-out "
                    "costs per operator tier (and per true terrain on simulated shards) and fails (exit 1, nothing "
                    "written) when adjacent tiers' mean costs differ by less than --min-tier-gap. Defaults from "
                    "the utility section of --config; options override it.")
    u.add_argument("--model", required=True, help="a run's model.pt (its visual encoder is frozen)")
    u.add_argument("--clusters", required=True, help="clusters.yaml or its folder")
    u.add_argument("--preferences", required=True, help="preferences.yaml (from `rank`)")
    u.add_argument("--data", nargs="+", required=True, help="training shards")
    u.add_argument("--val", nargs="+", help="held-out shards for the report and the tier check (default: the last "
                                            "--holdout of each training shard)")
    u.add_argument("--out", required=True, help="utility.pt")
    u.add_argument("--config", help="training YAML (default config/training.yaml), section utility")
    u.add_argument("--head", choices=["rank", "paper"], help="rank (default) | paper (exp(-u), calibrated)")
    u.add_argument("--epochs", type=count(1), help="passes over the samples (rank head: batches of 256 samples; "
                                              "paper head: 1024 pairs per step; default 300)")
    u.add_argument("--lr", type=float, help="Adam learning rate (default 1e-3)")
    u.add_argument("--margin", type=float, help="paper head: utility gap between adjacent tiers (default 1)")
    u.add_argument("--agreement-weight", dest="agreement_weight", type=float,
                   help="rank head: weight of the squared cost difference of two viewpoints (default 1)")
    u.add_argument("--min-tier-gap", dest="min_tier_gap", type=float,
                   help="cost units: required held-out mean(tier i+1) - mean(tier i) (default half the linear "
                        "targets' spacing, 0.5/(n-1) for n tiers: 0.1 for 6; 0 disables the check)")
    u.add_argument("--holdout", type=float, help="without --val: fraction of each training shard (its last "
                                                 "samples in time) held out (default 0.2)")
    u.add_argument("--seed", type=seed_arg, help="default 0")
    u.set_defaults(func=cmd_fit_utility)


def cmd_fit_utility(args):
    from ..utility import TierSeparationError

    check_output_file(args.out)
    options = {f.name: getattr(args, f.name, None) for f in dataclasses.fields(UtilityConfig)}  # None: not given
    cfg = UtilityConfig.load(args.config, **options)
    try:
        report, table = pipeline.fit_utility(args.model, args.clusters, args.preferences, args.data, args.out, cfg,
                                             val_paths=args.val)
    except TierSeparationError as exc:
        print(exc.table)
        log.error("fit-utility: %s", exc)
        return TierSeparationError.EXIT_CODE
    for k, v in report.items():
        if isinstance(v, float):
            print(f"{k}: {v:.3f}")
    print(table)
    return 0


def add_export(sub):
    x = sub.add_parser("export", help="one TorchScript file for the costmap nodelet (verified against eager)")
    x.add_argument("--model", required=True, help="a run's model.pt (the visual encoder)")
    x.add_argument("--utility", required=True, help="fit-utility's utility.pt (the cost head, clusters and ranking)")
    x.add_argument("--data", nargs="+", required=True, help="shards for the verification patches")
    x.add_argument("--novelty-data", dest="novelty_data", nargs="+",
                   help="held-out shards (e.g. the validation split) the novelty thresholds are calibrated on "
                        "(default: --data, which makes them tighter)")
    x.add_argument("--out", required=True, help="model file, e.g. sterling.pt")
    x.set_defaults(func=cmd_export)


def cmd_export(args):
    diff = pipeline.export(args.model, args.utility, args.data, args.out, novelty_data=args.novelty_data)
    print(f"wrote {args.out} (TorchScript matches eager to {diff:.1e})")
    return 0


def add_train_cost(sub):
    tc = sub.add_parser("train-cost", help="cost-model baselines: fully-supervised (ground truth) or RCA-like (IMU roughness)",
                        description="Trains a visual cost regressor end to end and exports it in the costmap contract.")
    tc.add_argument("data", nargs="+", help="training shards")
    tc.add_argument("--method", required=True, choices=["supervised", "rca", "ganav"],
                    help="supervised: ground-truth labels; rca: IMU roughness; ganav: supervised, named for the "
                         "GA-Nav-like baseline (train it on another domain's labelled shards)")
    tc.add_argument("--order-terrains", dest="order_terrains",
                    help='supervised: terrain preference, e.g. "cement_sidewalk>grass>bush" (costs linear in the tier)')
    tc.add_argument("--out", required=True, help="exported model file")
    tc.add_argument("--val", nargs="+", help="validation shards: keep the epoch of lowest held-out MSE and report "
                                            "held-out costs per preference tier")
    tc.add_argument("--epochs", type=count(1), help="training epochs, >= 1 (default train.epochs: 50)")
    tc.add_argument("--seed", type=seed_arg, help=f"random seed, in {SEED_RANGE} (default train.seed: 0)")
    tc.add_argument("--config", help="training YAML (default config/training.yaml), section train")
    tc.set_defaults(func=cmd_train_cost)


def cmd_train_cost(args):
    from ..train import TrainConfig

    check_output_file(args.out)
    cfg = from_config(args, "train", TrainConfig.from_dict, ("epochs", "seed"))
    diff = pipeline.train_cost(args.data, args.out, args.method, args.order_terrains or "", cfg,
                               val_paths=args.val or None)
    print(f"wrote {args.out} (TorchScript matches eager to {diff:.1e})")
    return 0
