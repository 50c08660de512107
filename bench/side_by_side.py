"""Time an older revision of the project and this tree side by side, in one run, interleaved.

    python bench/side_by_side.py REV [--rounds 3] [--repeats 3] [--no-demo]

REV (a commit, tag or branch) is checked out with ``git worktree`` into ``build/bench-trees/REV``. Its node
executables run from a shim environment (``build/bench-trees/REV-env``: this venv's interpreter and
site-packages, with REV's console scripts), so its demo runs REV's nodes. Each round runs
``bench/timings.py`` once per tree, alternating which goes first, and the table gives the medians over the
rounds and the ratio this / REV (for the real-time factor, higher is better).
"""
from __future__ import annotations

import argparse
import json
import os
import runpy
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TREES = ROOT / "build" / "bench-trees"
KEYS = (("slew_ms", "60-deg minimum-time slew, median [ms]"), ("pointing_s", "601-node pointing incl. build [s]"),
        ("transfer_ms", "Bryson-Ho transfer [ms]"), ("closed_loop_s", "closed loop in process, 600 s [s]"),
        ("demo_rtf", "demo through ROS, real-time factor [x]"))


def checkout(rev: str) -> Path:
    tree = TREES / rev
    if not tree.exists():
        TREES.mkdir(parents=True, exist_ok=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], check=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), rev], check=True,
                       stdout=subprocess.DEVNULL)
    return tree


def shim_env(tree: Path) -> Path:
    """An environment that is this venv's interpreter and packages with ``tree``'s console scripts -- and
    without this tree's editable install, whose import hook would otherwise win over ``tree`` on
    PYTHONPATH."""
    venv = Path(sys.prefix)
    env = tree.parent / f"{tree.name}-env"
    site = Path(next(p for p in sys.path if p.startswith(str(venv)) and p.endswith("site-packages")))
    env_site = env / site.relative_to(venv)
    env_site.mkdir(parents=True, exist_ok=True)
    (env / "bin").mkdir(parents=True, exist_ok=True)
    (env / "pyvenv.cfg").write_text((venv / "pyvenv.cfg").read_text())
    def mirror(src: Path, dst: Path, skip) -> None:
        for entry in src.iterdir():
            link = dst / entry.name
            if not skip(entry) and not link.exists() and not link.is_symlink():
                link.symlink_to(entry)
    mirror(site, env_site, lambda e: e.name.startswith(("__editable__", "spacecraft_gnc-")))
    mirror(venv / "lib", env / "lib", lambda e: e.name == site.parent.name)   # the ROS shared libraries
    for name in ("include", "share"):
        if (venv / name).exists() and not (env / name).exists():
            (env / name).symlink_to(venv / name)
    python = env / "bin" / "python"
    if not python.exists():
        python.symlink_to(venv / "bin" / "python")
    executables = runpy.run_path(str(tree / "setup.py"), run_name="side_by_side")["EXECUTABLES"]
    for name, target in executables.items():
        module, func = target.split(":")
        script = env / "bin" / name
        script.write_text(f"#!{python}\nimport sys\nfrom {module} import {func}\nsys.exit({func}())\n")
        script.chmod(0o755)
    return python


def run_timings(python: Path, tree: Path, args) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "AMENT_PREFIX_PATH": sys.prefix,
           "ROS_DOMAIN_ID": os.environ.get("ROS_DOMAIN_ID", "0"), "MPLBACKEND": "Agg"}
    cmd = [str(python), str(ROOT / "bench" / "timings.py"), "--repeats", str(args.repeats)]
    if args.no_demo:
        cmd.append("--no-demo")
    out = subprocess.run(cmd, env=env, cwd=tree, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"timings in {tree} failed:\n{out.stderr[-3000:]}")
    result = json.loads(out.stdout.strip().splitlines()[-1])
    if Path(result["tree"]).resolve() != tree.resolve():
        raise RuntimeError(f"timed {result['tree']} instead of {tree}: an import hook won over PYTHONPATH")
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rev")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-demo", action="store_true")
    args = ap.parse_args(argv)
    old_tree = checkout(args.rev)
    runs = {"old": [], "new": []}
    setups = {"old": (shim_env(old_tree), old_tree), "new": (Path(sys.executable), ROOT)}
    for r in range(args.rounds):
        for side in (("old", "new") if r % 2 == 0 else ("new", "old")):
            runs[side].append(run_timings(*setups[side], args))
            print(f"round {r + 1} {side}: " + ", ".join(f"{k} {v:.4g}" for k, v in runs[side][-1].items()
                                                        if k != "tree"), flush=True)
    print(f"\n{'median over ' + str(args.rounds) + ' rounds':44s} {args.rev[:12]:>12s} {'this tree':>12s} {'ratio':>8s}")
    for key, label in KEYS:
        if key not in runs["new"][0]:
            continue
        old = statistics.median(r[key] for r in runs["old"])
        new = statistics.median(r[key] for r in runs["new"])
        print(f"{label:44s} {old:12.4g} {new:12.4g} {new / old:8.3f}")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
