"""The generated MATLAB/Octave routines over a trajectory: one call per state (what a loop in a user's script
does) against one `<routine>_many` call on the same states, in one octave-cli process, same run.

    python bench/octave_many.py                # writes bench/OCTAVE.md
    python bench/octave_many.py --states 256 --repeats 3 --out /tmp/octave.md

For each three-link family chain and the 6-link mixed chain with inertia, S random states (seeded); each
timing is the median of --repeats runs, quoted per state; the _many results are checked against the
one-state calls (largest difference relative to the largest entry) before any time is quoted.
"""

from __future__ import annotations

import argparse
import datetime
import subprocess
import sys
import tempfile
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
if str(BENCH) not in sys.path:
    sys.path.insert(0, str(BENCH))

from codegen import family, machine, markdown, mixed_chain, tool_version  # noqa: E402

from chaindyn_cli import ChainSpec  # noqa: E402
from chaindyn_cli.engine.derivation import derive  # noqa: E402
from chaindyn_cli.engine.routines import ChainRoutines, build_routines  # noqa: E402
from chaindyn_cli.export import render_code  # noqa: E402

ROUTINES = ("mass_matrix", "inverse_dynamics", "forward_dynamics", "base_regressor")
SEED = 20261215

#: Each routine's arguments: state s's rows for the one-state call, all rows for the _many call.
ARGUMENTS = {
    "mass_matrix": ("q", "p"),
    "inverse_dynamics": ("q", "qd", "x", "p", "g"),
    "forward_dynamics": ("q", "qd", "x", "p", "g"),
    "base_regressor": ("q", "qd", "x", "k", "g"),
}
STATES = ("q", "qd", "x")

PROLOGUE = """
rand('seed', {seed});
S = {states}; repeats = {repeats}; n = {n};
q = (rand(S, n) - 0.5) * 6; qd = (rand(S, n) - 0.5) * 4; x = (rand(S, n) - 0.5) * 4;
p = 0.2 + rand(1, {np}); k = 0.2 + rand(1, {nk}); g = [0.3, -0.2, 9.81];
fid = fopen('{out}', 'w');
"""
ROUTINE = """
single = zeros(1, repeats); batch = zeros(1, repeats);
for rep = 1:repeats
  tic; for s = 1:S, r1 = {one}; end; single(rep) = toc;
  tic; rs = {many}; batch(rep) = toc;
end
worst = 0; scale = 0;
for s = 1:S
  r1 = {one};
  if ndims(rs) == 3, rm = rs(:, :, s); else, rm = rs(s, :).'; end
  worst = max(worst, max(abs(r1(:) - rm(:)))); scale = max(scale, max(abs(r1(:))));
end
fprintf(fid, '{name} %.9g %.9g %.3g\\n', median(single) / S, median(batch) / S, worst / max(scale, 1e-300));
"""


def driver_text(chain: ChainRoutines, states: int, repeats: int, out: Path) -> str:
    parts = [
        PROLOGUE.format(
            seed=SEED,
            states=states,
            repeats=repeats,
            n=chain.numlinks,
            np=len(chain.parameters),
            nk=max(len(chain.kinematic), 1),
            out=out,
        )
    ]
    for name in ROUTINES:
        if not any(r.name == name for r in chain.routines):
            continue
        one = ", ".join(f"{a}(s, :)" if a in STATES else a for a in ARGUMENTS[name])
        many = ", ".join(ARGUMENTS[name])
        parts.append(
            ROUTINE.format(
                name=name,
                one=f"{chain.identifier}_{name}({one})",
                many=f"{chain.identifier}_{name}_many({many})",
            )
        )
    return "".join(parts) + "fclose(fid);\n"


def time_chain(spec: ChainSpec, states: int, repeats: int, folder: Path) -> dict[str, tuple[float, float, float]]:
    chain = build_routines(spec, derive(spec))
    for file, text in render_code(chain, ("m",)).items():
        (folder / file).write_text(text, encoding="utf-8")
    out = folder / f"{chain.identifier}.txt"
    driver = folder / f"drive_{chain.identifier}.m"
    driver.write_text(driver_text(chain, states, repeats, out), encoding="utf-8")
    subprocess.run(
        ["octave-cli", "--no-gui", "--norc", "--quiet", "--no-history", str(driver)],
        cwd=folder,
        check=True,
        capture_output=True,
        text=True,
    )
    results = {}
    for line in out.read_text().splitlines():
        name, single, batch, worst = line.split()
        results[name] = (float(single), float(batch), float(worst))
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=1024)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", type=Path, default=BENCH / "OCTAVE.md")
    args = parser.parse_args(argv)
    specs = [s for s in family() if s.numlinks == 3] + [mixed_chain(6)]
    rows = []
    figures = {}
    with tempfile.TemporaryDirectory() as tmp:
        for spec in specs:
            print(f"{spec.name} ...", file=sys.stderr, flush=True)
            results = time_chain(spec, args.states, args.repeats, Path(tmp))
            figures[spec.name] = results
            for name, (single, batch, worst) in results.items():
                if worst > 1e-12:
                    raise AssertionError(f"{spec.name} {name}_many differs from {name} by {worst:.3g} (relative)")
                rows.append([spec.name, name, f"{single * 1e6:.1f}", f"{batch * 1e6:.3f}", f"{single / batch:.0f}x"])
    table = markdown(["chain", "routine", "one call per state (µs)", "_many, per state (µs)", "ratio"], rows)
    ratios = sorted(s / b for chain in figures.values() for s, b, _ in chain.values())
    text = "\n".join(
        [
            "# Generated MATLAB/Octave: one call per state against `<routine>_many`",
            "",
            f"`python bench/octave_many.py --states {args.states} --repeats {args.repeats}`, "
            f"{datetime.date.today().isoformat()}",
            "",
            machine(),
            f"- Octave: {tool_version(['octave-cli', '--version'])}",
            "",
            f"{args.states} random states per chain (seeded). Per state, the median of {args.repeats} runs of: a loop",
            "calling the one-state routine once per state (as a user's script or an ODE solver does), and one",
            "`<routine>_many` call on all of them (the states as rows; element-wise products on columns of S",
            "states). Each `_many` result is checked against the one-state calls (relative difference < 1e-12)",
            "before a time is quoted. The one-state files are scalar code, as before `_many` existed.",
            "",
            table,
            "",
            f"Ratio one call per state / `_many`: median {ratios[len(ratios) // 2]:.0f}x, "
            f"range {ratios[0]:.0f}-{ratios[-1]:.0f}x.",
            "",
        ]
    )
    args.out.write_text(text, encoding="utf-8")
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
