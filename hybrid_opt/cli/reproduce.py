"""``hybrid-opt reproduce``: every figure, the ledger, boundaries and designs as one report."""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["add_parser", "cmd_reproduce"]


def add_parser(sub) -> None:
    """Register ``reproduce`` on the sub-parsers ``sub``."""
    r = sub.add_parser("reproduce", help="regenerate the thesis figures and write a report "
                                         "(index.html, report.md)")
    r.add_argument("--figure", action="append", metavar="ID",
                   help="figure number, e.g. 5.3 (repeatable; default: every figure)")
    r.add_argument("--out", default="hybrid-opt-report", metavar="DIR",
                   help="output folder (default ./hybrid-opt-report; created if missing)")
    r.add_argument("--fast", action="store_true", help="coarser grids and shorter runs")
    r.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    r.add_argument("--sections", metavar="LIST",
                   help="comma list of the computed sections to build (ledger, modes, "
                        "boundaries, design, studies, digital) or 'all'; default: all, or "
                        "ledger,modes with --figure")
    r.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args) -> None:
    """``hybrid-opt reproduce``: write the report; notes for figures that did not draw."""
    from hybrid_opt.report.build import SECTIONS, ReproduceError, reproduce

    sections = None
    if args.sections is not None:
        sections = [v.strip() for v in args.sections.split(",") if v.strip()]
        sections = list(SECTIONS) if sections == ["all"] else sections
    data = reproduce(args.figure, args.out, fast=args.fast,
                     progress=False if args.quiet else None, sections=sections)
    bad = [f for f in data["figures"] if f["status"] != "ok"]
    for f in bad:
        print(f"hybrid-opt: note: figure {f['number']} {f['status']}: {f['reason']}",
              file=sys.stderr)
    print(f"wrote {Path(args.out) / 'index.html'} and {Path(args.out) / 'report.md'} "
          f"({len(data['figures']) - len(bad)} figure(s), {data['seconds']:.0f} s)")
    failed = [f["number"] for f in bad if f["status"] == "failed"]
    if failed:
        raise ReproduceError(f"figure(s) {', '.join(failed)} failed; the report lists why")
