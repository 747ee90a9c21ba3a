"""Real robots through chaindyn: import, derive, agreement with Pinocchio, and the reduction check.

For each arm of PyPI's example-robot-data (the double pendulum, SO-101, UR5, Panda, Unitree Z1, and a few
more): the joints and the relation pattern the import finds, its offsets; the time to derive (a) the first
three joints with the rest locked and the parameters symbolic and (b) every revolute joint with the robot's
numbers (CPU time of `derive()` in a fresh process, median of --repeats); the largest relative difference from
Pinocchio loading the same URDF (M, the gravity vectors and the velocity terms at random states); and the
family chain the arm reduces to under --ideal with its wrist locked (the first three joints kept), with the
size of what the idealisation leaves out. Writes bench/RESULTS-robots.md.

    python bench/robots.py                 # about 10 minutes on 2 cores
    python bench/robots.py --only ur5 so101 --repeats 1 --out /tmp/robots.md
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

ROBOTS = [
    # (key, file under example-robot-data's robots/, tip link or None)
    ("double_pendulum", "double_pendulum_description/urdf/double_pendulum.urdf", None),
    ("so101", "so_arm_description/urdf/so101.urdf", None),
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None),
    ("panda", "panda_description/urdf/panda.urdf", "panda_hand"),
    ("z1", "z1_description/urdf/z1.urdf", "link06"),
    ("ur10", "ur_description/urdf/ur10_robot.urdf", None),
    ("xarm7", "xarm_description/urdf/xarm7.urdf", None),
]


def worker(case: str, mode: str) -> dict:
    """One measurement in this (fresh) process: derive time and the difference from Pinocchio."""
    from test_urdf import ROBOTS as FOLDER
    from test_urdf import PinRobot, largest_difference, robot_numbers, snapped_text

    from chaindyn_cli.engine.derivation import derive
    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.model.urdf import import_urdf

    key, relative, tip = next(r for r in ROBOTS if r[0] == case)
    path = FOLDER / relative
    everything = import_urdf(path, tip=tip)
    if mode == "a":
        joints = everything.joints[:3]
        imported = import_urdf(path, joints=joints, symbolic=True)
        numbers = robot_numbers(import_urdf(path, joints=joints).text)
    else:
        joints, imported, numbers = everything.joints, everything, {}
    spec = parse_spec(imported.text, f"{key}.yaml")
    start = time.process_time()
    wall = time.perf_counter()
    d = derive(spec)
    cpu, wall = time.process_time() - start, time.perf_counter() - wall
    robot = PinRobot(snapped_text(path), joints)
    worst = largest_difference(spec, numbers, robot, seed=1)
    return {"cpu": cpu, "wall": wall, "ops": d.operation_count(), "difference": worst}


def describe(case: str) -> dict:
    """What the import finds, and the reduction check with the wrist locked (in this process)."""
    from test_urdf import ROBOTS as FOLDER

    from chaindyn_cli.check import reduce as reduction
    from chaindyn_cli.check import reduce_command
    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.model.urdf import import_urdf

    key, relative, tip = next(r for r in ROBOTS if r[0] == case)
    path = FOLDER / relative
    imported = import_urdf(path, tip=tip)
    spec = parse_spec(imported.text, f"{key}.yaml")
    offsets = [f"d_{link.index}" for link in spec.links if link.offset is not None]
    placed = [f"at {link.index}" for link in spec.links if link.at is not None]
    odd = [f"zero {link.index} = {float(link.zero):.3g} deg" for link in spec.links if link.zero % 90]
    out = {
        "joints": len(imported.joints),
        "relations": " ".join(imported.relations[1:]),
        "offsets": ", ".join(offsets + placed + odd) or "none",
        "snapped": max((e for _, e in imported.snapped), default=0.0),
    }
    if len(imported.joints) > 3:
        linkage, names, _ = reduce_command.load_model(path, tip)
        locks = {k: 0 for k in range(4, len(names) + 1)}
        verdict = reduction.prove(reduction.reduce_linkage(linkage, locks, ()), ideal=True)
        out["reduces_to"] = verdict.form.reframed.chain.name if verdict.reduces else "-"
        out["neglected"] = verdict.neglected
        out["proof"] = verdict.numeric
    return out


def measure(case: str, mode: str, repeats: int) -> dict:
    runs = []
    for _ in range(repeats):
        result = subprocess.run(
            [sys.executable, __file__, "--worker", case, mode], capture_output=True, text=True, check=True
        )
        runs.append(json.loads(result.stdout.strip().splitlines()[-1]))
    return {
        "cpu": statistics.median(r["cpu"] for r in runs),
        "wall": statistics.median(r["wall"] for r in runs),
        "ops": runs[0]["ops"],
        "difference": max(r["difference"] for r in runs),
        "n": len(runs),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", nargs="*", default=None, help="robot keys")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=BENCH / "RESULTS-robots.md")
    parser.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(worker(*args.worker)))
        return
    chosen = [r for r in ROBOTS if args.only is None or r[0] in args.only]
    rows = []
    for key, relative, tip in chosen:
        info = describe(key)
        a = measure(key, "a", args.repeats)
        b = measure(key, "b", args.repeats)
        rows.append((key, relative, tip, info, a, b))
        print(key, info, a, b, flush=True)
    lines = [
        "# Real robots: import, derive, Pinocchio, reduce",
        "",
        f"`python bench/robots.py` ({time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC; {platform.platform()}, "
        f"Python {platform.python_version()}; medians of {args.repeats} fresh processes; CPU time of `derive()`,",
        "wall time in brackets - the machine is shared, read CPU time).",
        "",
        "| robot (example-robot-data) | joints | relations found (links 2..n) | offsets, off-line joints,"
        " odd zero angles | (a) 3 joints, symbolic | (b) all joints, numbers | ops (b) |"
        " largest difference from Pinocchio (a) / (b) |"
        " with the wrist locked, --ideal | left out (M / tau) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, relative, tip, info, a, b in rows:
        where = relative + (f" (--tip {tip})" if tip else "")
        reduction = info.get("reduces_to", "(3 joints or fewer)")
        left = info.get("neglected")
        left_text = f"{100 * left[0]:.2g} % / {100 * left[1]:.2g} %" if left else "-"
        lines.append(
            f"| {key}: `{where}` | {info['joints']} | {info['relations'] or '-'} | {info['offsets']} | "
            f"{a['cpu']:.2f} s ({a['wall']:.2f} s) | {b['cpu']:.2f} s ({b['wall']:.2f} s) | {b['ops']:,} | "
            f"{a['difference']:.1e} / {b['difference']:.1e} | {reduction} | {left_text} |"
        )
    lines += [
        "",
        "Notes",
        "- (a): `chaindyn import --joints <first three> --symbolic`, parameters symbolic, then evaluated at the",
        "  robot's numbers; (b): `chaindyn import` (every revolute joint, or those to --tip), numbers substituted.",
        "- The difference is the largest |ours - Pinocchio| over the largest |Pinocchio| of M, G_x, G_y, G_z and the",
        "  velocity terms at 4 random states, with Pinocchio loading the same URDF (angles the file writes as 1.5708",
        "  for pi/2 written as pi/2, as the import reads them).",
        "- Reduction: `chaindyn reduce ROBOT.urdf --lock 4,...,n --ideal`; 'left out' is the size of what the",
        "  family's idealisation drops (offsets along axes, COGs off the link line, products of inertia): the largest",
        "  difference in M and in tau over the largest entry, at 20 random states.",
    ]
    args.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
