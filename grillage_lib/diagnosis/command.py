"""``grillage diagnose BRIDGE RECORDINGS [--report FILE] [--figures DIR]`` (the lead wires
:func:`add_parser` into :mod:`grillage_lib.cli`)."""
from __future__ import annotations

import json


def add_parser(subparsers, common):
    """Add the ``diagnose`` subcommand; ``common`` adds --json, --units and --debug."""
    sp = subparsers.add_parser(
        "diagnose", help="locate and explain model-recording mismatch",
        description="Compare a bridge model with load-test recordings: estimate the nuisances, "
                    "locate the mismatch, name the missing physics from the library of "
                    "mechanisms, fit it and show the fit before and after (calibration and "
                    "held-out runs).")
    sp.add_argument("bridge", help="bridge file (explicit or engineering form)")
    sp.add_argument("recordings", help="recordings folder (sensors.csv, runs.csv, runs/, "
                                       "vehicles/)")
    sp.add_argument("--report", default=None, help="write the JSON report to this file")
    sp.add_argument("--figures", default=None, help="write the figures to this folder")
    sp.add_argument("--heldout", default=None,
                    help="comma-separated run ids kept out of every fit (default: every third run)")
    sp.add_argument("--idealisation-scale", type=float, default=1.0,
                    help="multiply the model-form budget's idealisation allowance (default 1, "
                         "for a grillage of a real bridge; 0 leaves only the measured "
                         "discretisation part, for records of the same idealisation)")
    sp.add_argument("--verbose", action="store_true", help="print progress")
    common(sp)
    sp.set_defaults(func=cmd_diagnose)
    return sp


def cmd_diagnose(args):
    from . import diagnose

    held = [h.strip() for h in args.heldout.split(",")] if getattr(args, "heldout", None) else None
    res = diagnose(args.bridge, args.recordings, heldout=held, report=args.report,
                   figures=args.figures, verbose=getattr(args, "verbose", False),
                   idealisation_scale=getattr(args, "idealisation_scale", 1.0))
    if getattr(args, "json", False):
        print(json.dumps(res.report(), indent=2))
    else:
        print(res.text())
        if args.report:
            print(f"wrote {args.report}")
        if args.figures:
            print(f"wrote figures to {args.figures}")
    return res
