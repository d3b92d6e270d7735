"""``tumbler reproduce``: regenerate the paper's figures and a claim-by-claim summary."""

from __future__ import annotations

__all__ = ["register", "run_fn"]

_HELP = """\
Regenerate every figure of Zaman et al., Nat. Commun. 9, 3122 (2018) that the
models compute, with the paper's parameters, into DIR (PNG files, GIF
animations for the SI videos), plus summary.md and summary.json: the numbers
behind each figure next to the paper's statement they check.  Names: panels
(fig1d, fig5a, ed1c, video1, ...) or groups (fig1 ... fig6, ed1, videos, all);
see --list.  The output folder and the memory the run needs are checked
before anything is computed.
"""


def register(subparsers) -> None:
    from .args import SHORT_OPTIONS, add_out_arg, add_progress_arg

    p = subparsers.add_parser("reproduce", help="regenerate the paper's figures and a summary",
                              description=_HELP)
    p.add_argument("--figure", SHORT_OPTIONS["--figure"], dest="figures", metavar="NAME", action="extend", nargs="+",
                   help="panel or group to make (repeatable; default: all)")
    add_out_arg(p, "DIR", "output directory, created if its parent exists (default: ./paper-figures)",
                default="paper-figures")
    p.add_argument("--quick", action="store_true",
                   help="reduced tracer counts: a few minutes on a laptop")
    p.add_argument("--list", action="store_true", help="list the panels and exit")
    add_progress_arg(p)
    p.set_defaults(func=run_fn)


def run_fn(args) -> int:
    import os

    from pwi_geom import check_output_path

    from tumbler import reproduce as R

    from .args import progress_from_args

    if getattr(args, "list", False):
        for name, panel in R.PANELS.items():
            print(f"{name:9s} {str(panel.protocol):10s} {panel.title}")
        print("groups: " + ", ".join(sorted(R.GROUPS)))
        return 0
    names = R.resolve_names(args.figures)
    check_output_path(args.out, "--out", directory=True)
    settings = R.Settings.for_mode(bool(args.quick))
    R.check_memory(settings, names)
    import os

    try:  # the output folder exists before anything is computed
        os.makedirs(args.out, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--out {args.out}: cannot create the folder ({exc.strerror})") from None
    result = R.reproduce(names, out_dir=args.out, settings=settings, progress=progress_from_args(args))
    failed = [n for n, r in result["panels"].items() if r["status"].startswith("failed")]
    done = [n for n, r in result["panels"].items() if r["status"] == "done"]
    print(f"{len(done)} of {len(result['panels'])} panels made in {args.out}; "
          f"summary: {os.path.join(args.out, 'summary.md')}")
    if failed:
        print(f"failed: {', '.join(failed)}")
        return 1
    return 0
