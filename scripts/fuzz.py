"""The long fuzz run of the FMI 2.0 C API (tests/fuzz_capi.py): seeded random call sequences
over every FMU given (default: every .fmu in target/fmu/), each case in a child process with a
time limit. Prints a summary (cases, FMI calls, failing cases by kind, wall time) and, for every
distinct failure (kind, function, FMU), the number of cases and a minimal reproducer (a Python
snippet to run from the repository root).

    .venv/bin/python scripts/fuzz.py --cases 4000 --seed 1
    .venv/bin/python scripts/fuzz.py --cases 500 --seed 7 --fmu target/fmu/Planar2RArm.fmu
    .venv/bin/python scripts/fuzz.py --replay 1234 --primary 0     # one case, its lines and outcome

The primary FMU of case k (the one most of its instances belong to) cycles over the FMUs given;
every FMU given is loaded in every case. Exit status 1 if any case failed.
"""
import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import fuzz_capi as fz  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=4000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--fmu", nargs="+", default=None, help="FMUs to load in every case (default: target/fmu/*.fmu)")
    ap.add_argument("--workers", type=int, default=2, help="child processes running at once")
    ap.add_argument("--timeout", type=float, default=fz.DEFAULT_TIMEOUT, help="seconds per case")
    ap.add_argument("--memory", type=float, default=fz.DEFAULT_MEMORY_LIMIT / 2**30, help="address-space limit per case, GiB")
    ap.add_argument("--min-calls", type=int, default=20)
    ap.add_argument("--max-calls", type=int, default=200)
    ap.add_argument("--no-shrink", action="store_true", help="print the first failing case of each kind as is")
    ap.add_argument("--shrink-budget", type=float, default=120.0, help="seconds of shrinking per distinct failure")
    ap.add_argument("--max-shrinks", type=int, default=30)
    ap.add_argument("--json", type=Path, help="also write the summary and the reproducers to this file")
    ap.add_argument("--write-docs", action="store_true", help="put the summary into docs/robustness.md")
    ap.add_argument("--replay", type=int, help="run only the case of this seed and print its lines")
    ap.add_argument("--primary", type=int, default=0, help="with --replay: index of the primary FMU")
    args = ap.parse_args(argv)

    fmus = args.fmu or sorted(str(p) for p in (ROOT / "target" / "fmu").glob("*.fmu"))
    if not fmus:
        sys.exit("no FMU given and none in target/fmu/: build them with `cargo run --release -p fmu-build`")
    mem = int(args.memory * 2**30) if args.memory > 0 else None

    if args.replay is not None:
        with fz.Runner(fmus, workers=1, timeout=args.timeout, mem_limit=mem) as runner:
            case = runner.case(args.primary, args.replay, args.min_calls, args.max_calls)
            o = runner.run(case)
            print("\n".join(fz._relpath(x) for x in o.lines))
            print(f"# {o.kind or 'passed'} {o.fn or ''} {o.model or ''} {o.detail}")
            if o.stderr.strip():
                print("# stderr:", o.stderr.strip()[-1500:])
        return 1 if o.failed else 0

    header = (f"fuzzing {len(fmus)} FMU(s): {', '.join(Path(f).name for f in fmus)}; {args.cases} cases from seed {args.seed}, "
              f"{args.workers} workers, {args.timeout} s per case")
    print(header, flush=True)
    t0 = time.monotonic()
    summary = fz.fuzz(fmus, args.cases, args.seed, workers=args.workers, timeout=args.timeout, mem_limit=mem,
                      shrink_failures=not args.no_shrink, shrink_budget=args.shrink_budget, max_shrinks=args.max_shrinks,
                      progress=max(1, args.cases // 20), min_calls=args.min_calls, max_calls=args.max_calls)
    print()
    print(summary.report())
    print(f"\nwall time {time.monotonic() - t0:.1f} s (fuzzing and shrinking)")
    if args.write_docs:
        sys.path.insert(0, str(ROOT / "scripts"))
        from docs_tables import splice
        splice(ROOT / "docs" / "robustness.md", "fuzz_run",
               f"Last long run (`.venv/bin/python scripts/fuzz.py --cases {args.cases} --seed {args.seed} --write-docs`, "
               f"{args.workers} workers on this 2-core machine):\n\n```text\n{header}\n{summary.report()}\n```")
    if args.json:
        args.json.write_text(json.dumps({
            "cases": summary.cases, "calls": summary.calls, "wall": summary.wall, "kinds": summary.kinds,
            "failures": [{"kind": f.signature[0], "function": f.signature[1], "model": f.signature[2], "cases": f.count,
                          "first_seed": f.first_case["seed"], "primary": f.first_case["primary"],
                          "detail": (f.minimal_outcome or f.outcome).detail, "reproducer": f.reproducer}
                         for f in summary.failures.values()],
        }, indent=1))
    return 1 if summary.failures else 0


if __name__ == "__main__":
    sys.exit(main())
