#!/usr/bin/env python3
"""Whole-case benchmark (issue 5): runs bundled presets end to end with the CLI and prints, per
case, the outcome, time steps, wall time with the share of each stage (panels, particles,
structure, mapping), FSI iterations per step, peak memory and the cycle-averaged C_T and eta.

Usage: bench/cases/run_cases.py [PRESET[:CYCLES][@SCHEME] ...]
  default: smoke heathcote-wing manta-free manta-baseline (as bundled). ":CYCLES" overrides
  /numerics/cycles (e.g. manta-baseline:0.25 for a quick look); "@SCHEME" the coupling scheme
  /numerics/coupling/scheme (e.g. "manta-baseline manta-baseline@aitken" compares the preset's
  IQN-ILS with Aitken, iterations per step and time, in one invocation). The runs use every core
  (MANTAFSI_THREADS sets the solver threads); case and results go to build/bench-cases/ (or
  $MANTAFSI_BENCH_OUT). A case that fails (e.g. the coupling diverges) is reported with its
  typed reason, not hidden.
"""
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("MANTAFSI_BIN", ROOT / "build" / os.environ.get("MANTAFSI_PRESET", "release") / "server" / "mantafsi"))
OUT = Path(os.environ.get("MANTAFSI_BENCH_OUT", ROOT / "build" / "bench-cases"))
DEFAULT = ["smoke", "heathcote-wing", "manta-free", "manta-baseline"]


def run(spec):
    spec_no_scheme, _, scheme = spec.partition("@")
    name, _, cycles = spec_no_scheme.partition(":")
    out = OUT / spec.replace(":", "-").replace("@", "-")
    # A fresh folder: files of an earlier run must not pass for this one's.
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)
    case = json.loads(subprocess.run([str(BIN), "presets", name], check=True, capture_output=True, text=True).stdout)
    numerics = case["numerics"]
    if cycles:
        # The duration the way the preset gives it (cycles, or an end time of cycles / f), and
        # only the snapshots that still fall inside the run.
        # Exactly that many cycles: a preset that runs until periodic stops at them instead.
        numerics.pop("untilPeriodic", None)
        if "cycles" in numerics:
            numerics["cycles"] = float(cycles)
            end = float(cycles) / case["motion"]["frequency"]
        else:
            end = float(cycles) / case["motion"]["frequency"]
            numerics["endTime"] = end
        outputs = case.get("outputs", {})
        if "snapshotTimes" in outputs:
            outputs["snapshotTimes"] = [t for t in outputs["snapshotTimes"] if t <= end] or [end]
    if scheme:
        numerics.setdefault("coupling", {})["scheme"] = scheme
    case_file = out / "case.json"
    case_file.write_text(json.dumps(case, indent=2))
    env = dict(os.environ)
    cmd = [str(BIN), "run", str(case_file), "--out", str(out / "run"), "--quiet"]
    if "MANTAFSI_THREADS" in env:
        cmd += ["--threads", env["MANTAFSI_THREADS"]]
    t0 = time.monotonic()
    subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL)
    wall = time.monotonic() - t0
    result = out / "run" / "summary.json"
    if not result.exists():
        sys.exit(f"{spec}: the run wrote no summary (see the message above)")
    label = name + (f" ({cycles} cycles)" if cycles else "") + (f" [{scheme}]" if scheme else "")
    return label, wall, json.loads(result.read_text())


def fmt(v, spec="{:.4g}"):
    return spec.format(v) if isinstance(v, (int, float)) else "-"


def main():
    if not BIN.exists():
        sys.exit(f"no mantafsi at {BIN}: build first (./dev.sh test or cmake --build build/release)")
    specs = sys.argv[1:] or DEFAULT
    print(f"{'case':34} {'status':10} {'steps':>5} {'wall s':>8} {'panels':>7} {'partic.':>7} {'struct.':>7} {'mapping':>7} "
          f"{'FSI it/step':>11} {'max':>4} {'unconv.':>7} {'peak MiB':>9} {'C_T':>8} {'eta':>8}")
    for spec in specs:
        label, wall, s = run(spec)
        w = s.get("wallTime", {})
        total = w.get("total") or 0.0
        share = lambda k: fmt(100.0 * w[k] / total, "{:.1f}%") if total and k in w else "-"
        fsi = s.get("fsi", {})
        status = s.get("status", "?") + ("" if not s.get("failure") else f" ({s['failure'].get('kind')})")
        mem = s.get("peakMemoryBytes")
        print(f"{label:34} {status:10} {s.get('steps', 0):>5} {fmt(wall, '{:.1f}'):>8} {share('panels'):>7} {share('particles'):>7} "
              f"{share('structure'):>7} {share('mapping'):>7} {fmt(fsi.get('iterationsMean'), '{:.2f}'):>11} "
              f"{fmt(fsi.get('iterationsMax'), '{:.0f}'):>4} {fmt(fsi.get('unconvergedSteps'), '{:.0f}'):>7} "
              f"{fmt(mem / 2**20 if isinstance(mem, (int, float)) else None, '{:.0f}'):>9} "
              f"{fmt(s.get('thrustCoefficient')):>8} {fmt(s.get('efficiency')):>8}")
        if s.get("failure"):
            print(f"{'':34} {s['failure'].get('message', '')}")


if __name__ == "__main__":
    main()
