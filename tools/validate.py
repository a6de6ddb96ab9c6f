#!/usr/bin/env python3
"""Regenerates the validation report docs/validation.md and its plots (docs/validation/*.png).

Run it through `./dev.sh validate [--quick]`, which installs the packages (stage `validate`:
python3-matplotlib) and builds the program and the verification tests it reads first.

Levels:
  --quick   the verification ladder (convergence figures the tests compute, exported as gtest
            properties) and every preset run to its end;
  (full)    the same and the studies of schema/studies/ (an hour or more on 2 cores).

Every plot is labelled with the build (git describe) and the command that made it; the
report states how long each part and the whole took.
"""

import argparse
import csv
import datetime
import json
import math
import os
import pathlib
import platform
import shlex
import shutil
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)

ROOT = pathlib.Path(__file__).resolve().parent.parent
PRESETS = ["smoke", "manta-baseline", "manta-free", "heathcote-wing", "heathcote-wing-real", "manta-static-grid", "swept-fin", "swept-fin-mesh"]
STUDIES = [
    "fixed-vs-free",
    "stiffness",
    "waveform",
    "mass-distribution",
    "mesh-independence",
    "mesh-independence-fixed-wake",
    "heathcote-frequency",
]
# The verification executables whose tests export convergence series (tests/verification,
# mantafsi::testing::reportFigure), with the gtest filter that selects those tests.
VERIFICATION = [
    ("tests/verification/panel/mantafsi_panel_verification_tests", "*SphereSurfacePressure*"),
    ("tests/verification/vortex/vortex_fast_vs_direct_tests", "*"),
    ("tests/verification/structure/structure_LargeDeflectionTest", "*"),
]


class Report:
    """Collects the Markdown text and the plots, each plot stamped with build and command."""

    def __init__(self, out_dir, build, command):
        self.out_dir = out_dir
        self.plot_dir = out_dir / "validation"
        self.build = build
        self.command = command
        self.lines = []
        self.plot_dir.mkdir(parents=True, exist_ok=True)
        for old in self.plot_dir.glob("*.png"):
            old.unlink()

    def add(self, *lines):
        self.lines.extend(lines)

    def table(self, header, rows):
        self.add("| " + " | ".join(header) + " |", "|" + "---|" * len(header))
        for r in rows:
            self.add("| " + " | ".join(str(c) for c in r) + " |")
        self.add("")

    def figure(self, name, fig, caption):
        fig.text(
            0.01,
            0.005,
            f"mantafsi {self.build} · {self.command}",
            fontsize=7,
            color="0.4",
            ha="left",
            va="bottom",
        )
        fig.tight_layout(rect=(0, 0.03, 1, 1))
        path = self.plot_dir / f"{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        self.add(f"![{caption}](validation/{name}.png)", "", f"*{caption}*", "")


def fmt(v, digits=3):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if isinstance(v, (int, float)):
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.0f}"
    return str(v)


def duration(seconds):
    seconds = int(round(seconds))
    if seconds < 120:
        return f"{seconds} s"
    return f"{seconds // 60} min {seconds % 60:02d} s"


def observed_orders(xs, ys, refine):
    """Orders log(e_k-1 / e_k) / log(refinement ratio of x)."""
    out = []
    for k in range(1, len(xs)):
        ratio = refine(xs[k] / xs[k - 1])
        out.append(math.log(ys[k - 1] / ys[k]) / math.log(ratio) if ys[k] > 0 else float("nan"))
    return out


# --- verification -------------------------------------------------------------------------


def run_verification(build_dir, work):
    """Runs the verification executables with JSON output; returns (tests, series)."""
    tests, series = [], {}
    for exe, flt in VERIFICATION:
        path = build_dir / exe
        out = work / (pathlib.Path(exe).name + ".json")
        started = time.monotonic()
        proc = subprocess.run(
            [str(path), f"--gtest_filter={flt}", f"--gtest_output=json:{out}"],
            capture_output=True,
            text=True,
        )
        took = time.monotonic() - started
        if not out.exists():
            raise SystemExit(f"{path} wrote no results (exit {proc.returncode}):\n{proc.stderr}")
        data = json.loads(out.read_text())
        for suite in data["testsuites"]:
            for t in suite["testsuite"]:
                failed = bool(t.get("failures"))
                tests.append((f"{suite['name']}.{t['name']}", "failed" if failed else "passed", t["time"]))
                for key, value in t.items():
                    if "|" in key:
                        name, x = key.split("|", 1)
                        series.setdefault(name, []).append((float(x), float(value)))
        print(f"[validate] {pathlib.Path(exe).name}: exit {proc.returncode}, {took:.1f} s", file=sys.stderr)
    for name in series:
        series[name].sort()
    return tests, series


def verification_section(rep, tests, series, took):
    rep.add("## Verification ladder", "")
    rep.add(
        "The analytic checks of SPEC §10 as the verification tests compute them; each point below "
        "is a figure a test records (`mantafsi::testing::reportFigure`, read from gtest's JSON "
        f"output). This part took {duration(took)}.",
        "",
    )
    if "sphere_max_cp_error" in series:
        pts = series["sphere_max_cp_error"]
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        orders = observed_orders(xs, ys, lambda r: math.sqrt(r))  # panels ∝ 1/h²: orders in h
        rep.add("### Potential flow past a sphere", "")
        rep.add(
            "Maximum |C_p − (1 − 9/4 sin²θ)| over the panels of a half sphere with a symmetry "
            "plane (`PanelSolver.SphereSurfacePressureConvergesToTheAnalyticSolution`; the test "
            "requires order ≥ 1 and an error below 0.02 on the finest mesh).",
            "",
        )
        rep.table(
            ["panels (half)", "max C_p error", "observed order in h"],
            [(int(x), fmt(y), fmt(o, 3) if i else "—") for i, (x, y, o) in enumerate(zip(xs, ys, [None] + orders))],
        )
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
        ax.loglog(xs, ys, "o-", label="max |C_p error|")
        ref = [ys[0] * (xs[0] / x) ** 0.5 for x in xs]
        ax.loglog(xs, ref, "--", color="0.5", label="first order in h (∝ N^-1/2)")
        ax.loglog(xs, [ys[0] * xs[0] / x for x in xs], ":", color="0.5", label="second order in h (∝ N^-1)")
        ax.set_xlabel("panels on the half sphere, N")
        ax.set_ylabel("max |C_p − C_p,exact| [-]")
        ax.set_title("Sphere: surface pressure error")
        ax.legend()
        rep.figure("sphere-cp-error", fig, "Sphere C_p error against panels, observed orders " + ", ".join(fmt(o) for o in orders))
    fmm = {k: v for k, v in series.items() if k.startswith("fmm_")}
    if fmm:
        rep.add("### Fast summation against the direct sum", "")
        rep.add(
            "Relative RMS error of the fast multipole summation's velocity and velocity gradient "
            "against the direct O(N²) sum, on random particles in a cube and on a wake sheet, "
            "against the expansion order (`FastVsDirect.*`; the default order 9 must stay within "
            "10⁻⁴ and the error must fall with the order).",
            "",
        )
        orders = sorted({int(x) for v in fmm.values() for x, _ in v})
        rows = []
        for o in orders:
            row = [o]
            for key in ("fmm_random_velocity_error", "fmm_random_gradient_error", "fmm_sheet_velocity_error", "fmm_sheet_gradient_error"):
                row.append(fmt(dict(fmm.get(key, [])).get(float(o))))
            rows.append(row)
        rep.table(["order p", "cube: velocity", "cube: gradient", "sheet: velocity", "sheet: gradient"], rows)
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
        for key, label in (
            ("fmm_random_velocity_error", "cube, velocity"),
            ("fmm_random_gradient_error", "cube, gradient"),
            ("fmm_sheet_velocity_error", "sheet, velocity"),
            ("fmm_sheet_gradient_error", "sheet, gradient"),
        ):
            if key in fmm:
                ax.semilogy([p[0] for p in fmm[key]], [p[1] for p in fmm[key]], "o-", label=label)
        ax.axhline(1e-4, color="0.5", ls="--", label="promised accuracy 1e-4")
        ax.set_xlabel("expansion order p")
        ax.set_ylabel("relative RMS error [-]")
        ax.set_title("Fast summation error against order")
        ax.legend(fontsize=8)
        rep.figure("fmm-error-order", fig, "Fast summation error against expansion order")
    if "cantilever_elastica_tip_error" in series:
        pts = series["cantilever_elastica_tip_error"]
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        orders = observed_orders(xs, ys, lambda r: r)
        rep.add("### Cantilever under end shear (elastica)", "")
        rep.add(
            "Relative error of the tip deflection of a cantilever of co-rotational beam elements "
            "under the end shear P L²/EI = 4 against Mattiasson's elastica w/L = 0.66996 "
            "(`LargeDeflection.BeamElasticaTipConvergesWithElements`; order ≥ 1.8 required).",
            "",
        )
        rep.table(
            ["elements", "tip error", "observed order"],
            [(int(x), fmt(y), fmt(o) if i else "—") for i, (x, y, o) in enumerate(zip(xs, ys, [None] + orders))],
        )
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
        ax.loglog(xs, ys, "o-", label="|w/w_elastica − 1|")
        ax.loglog(xs, [ys[0] * (xs[0] / x) ** 2 for x in xs], "--", color="0.5", label="second order")
        ax.set_xlabel("beam elements")
        ax.set_ylabel("relative tip deflection error [-]")
        ax.set_title("Cantilever elastica: tip error")
        ax.legend()
        rep.figure("cantilever-error", fig, "Cantilever tip error against elements, observed orders " + ", ".join(fmt(o) for o in orders))
    rep.add("### Tests run for these figures", "")
    rep.table(["test", "result", "time"], tests)


# --- presets ------------------------------------------------------------------------------


def read_timeseries(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols = {}
    for r in rows:
        for k, v in r.items():
            try:
                cols.setdefault(k, []).append(float(v) if v != "" else float("nan"))
            except ValueError:
                cols.setdefault(k, []).append(float("nan"))
    return cols


def run_case(binary, spec, out, extra=()):
    shutil.rmtree(out, ignore_errors=True)
    started = time.monotonic()
    proc = subprocess.run([str(binary), "run", spec, "--out", str(out), "--quiet", *extra], capture_output=True, text=True)
    took = time.monotonic() - started
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else {}
    print(f"[validate] {spec}: exit {proc.returncode}, {took:.0f} s", file=sys.stderr)
    return summary, took, proc.returncode


def tracked(summary, name):
    for t in summary.get("tracked", []):
        if t.get("name") == name:
            return t
    return {}


def presets_section(rep, binary, work):
    rep.add("## Presets", "")
    rows, runs = [], {}
    started = time.monotonic()
    for name in PRESETS:
        out = work / "presets" / name
        summary, took, rc = run_case(binary, f"preset:{name}", out)
        runs[name] = (summary, out)
        fsi = summary.get("fsi", {})
        force = (summary.get("lastCycle") or {}).get("meanForce")
        rows.append(
            (
                f"`{name}`",
                summary.get("status", f"exit {rc}"),
                summary.get("steps", "—"),
                fmt(summary.get("thrustCoefficient")),
                fmt(summary.get("efficiency")),
                fmt(tracked(summary, "Tip").get("amplitude") or summary.get("tipRootAmplitudeRatio")),
                fmt(summary.get("heaveAmplitude")) if name == "manta-free" else "—",
                fmt(math.sqrt(sum(c * c for c in force))) if force else "—",
                fmt((summary.get("cavitation") or {}).get("lastCycleThrustShare")),
                f"{fmt(fsi.get('iterationsMean'), 2)} ({fsi.get('unconvergedSteps', '—')})",
                duration(took),
            )
        )
    took_all = time.monotonic() - started
    rep.add(
        "Each preset run to its end with `mantafsi run preset:NAME --out DIR` (its pictures and "
        f"ParaView files included); this part took {duration(took_all)}. C_T and η over the last "
        "complete cycle; the tip column is the manta tip's heave amplitude in root chords, or "
        "the heaving wing's tip/root amplitude ratio; the force is the magnitude of the mean "
        "force over the last cycle (the static case: over its whole run, start-up included); "
        "'thrust below p_v' is the share of the last cycle's thrust carried by panels whose "
        "potential-flow pressure is below the water's vapour pressure (summary.json cavitation).",
        "",
    )
    rep.table(
        ["preset", "status", "steps", "C_T", "η", "tip", "heave [m]", "mean force [N]", "thrust below p_v", "coupling it./step (at cap)", "wall time"],
        rows,
    )
    # Time histories of the flapping cases.
    fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=False)
    for name, style in (("manta-baseline", "-"), ("manta-free", "--"), ("smoke", ":")):
        if name not in runs:
            continue
        summary, out = runs[name]
        if not (out / "timeseries.csv").exists():
            continue
        ts = read_timeseries(out / "timeseries.csv")
        axes[0].plot(ts["t_s"], ts["CT"], style, label=name)
        tip = next((k for k in ts if k.startswith("dz_Tip")), None)
        if tip:
            axes[1].plot(ts["t_s"], ts[tip], style, label=name)
        axes[2].plot(ts["t_s"], ts["body_z_m"], style, label=name)
    axes[0].set_ylabel("C_T(t) [-]")
    axes[1].set_ylabel("tip heave [root chords]")
    axes[2].set_ylabel("body heave z [m]")
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_title("Manta presets: thrust coefficient, tip and body heave")
    rep.figure("manta-time-histories", fig, "manta-baseline and manta-free: C_T(t), tip heave and body heave")
    summary, out = runs.get("heathcote-wing", ({}, work / "none"))
    if (out / "timeseries.csv").exists():
        ts = read_timeseries(out / "timeseries.csv")
        fig, axes = plt.subplots(2, 1, figsize=(7, 5.5))
        axes[0].plot(ts["t_s"], ts["CT"])
        axes[0].set_ylabel("C_T(t) [-]")
        axes[0].set_xlabel("t [s]")
        axes[0].set_title("heathcote-wing: thrust coefficient and leading-edge response")
        axes[0].grid(alpha=0.3)
        le = sorted((float(t["name"][2:]), t["amplitude"], t["phaseLagDeg"]) for t in summary.get("tracked", []) if t["name"].startswith("LE"))
        stations = [(y, a / le[0][1], lag) for y, a, lag in le] if le and le[0][1] > 0 else []
        if stations:
            ax = axes[1]
            ax.plot([s[0] for s in stations], [s[1] for s in stations], "o-", label="amplitude / root amplitude")
            ax.set_xlabel("spanwise station y / semi-span [-]")
            ax.set_ylabel("LE heave amplitude / root [-]")
            ax2 = ax.twinx()
            ax2.plot([s[0] for s in stations], [s[2] for s in stations], "s--", color="C1", label="phase lag")
            ax2.set_ylabel("phase lag behind the root [deg]")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper left", fontsize=8)
            ax2.legend(loc="lower right", fontsize=8)
        rep.figure("wing-response", fig, "heathcote-wing: C_T(t) and the leading edge's amplitude and phase along the span, last cycle")
    return took_all


# --- studies ------------------------------------------------------------------------------


def study_rows(out):
    with open(out / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        summary_path = out / r["case"] / "summary.json"
        r["summary"] = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    return rows


def num(r, key):
    try:
        return float(r[key])
    except (KeyError, TypeError, ValueError):
        return float("nan")


def completed(r):
    """A case that ran to its end: only its figures are results (a failed case's are partial)."""
    return r.get("status") == "successful"


def mark_failed(ax, xs):
    """Failed cases at their abscissa, on the axis's bottom edge: they have no value to plot."""
    if xs:
        ax.plot(xs, [0.0] * len(xs), "x", color="red", markersize=9, clip_on=False, transform=ax.get_xaxis_transform(),
                label="a case failed (table)")


def plot_fixed_free(rep, name, rows, pointer, xlabel, title):
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    for freedom, style in (("fixed", "o-"), ("free-z", "s--")):
        sel = sorted((num(r, pointer), num(r, "CT"), num(r, "efficiency"))
                     for r in rows if r.get("/structure/bodyFreedom") == freedom and completed(r))
        axes[0].plot([s[0] for s in sel], [s[1] for s in sel], style, label=f"body {freedom}")
        axes[1].plot([s[0] for s in sel], [s[2] for s in sel], style, label=f"body {freedom}")
    failed = sorted({num(r, pointer) for r in rows if not completed(r)})
    for ax in axes:
        mark_failed(ax, failed)
    axes[0].set_ylabel("C_T, last cycle [-]")
    axes[1].set_ylabel("η, last cycle [-]")
    for ax in axes:
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    if pointer == "/structure/stiffnessFactor":
        for ax in axes:
            ax.set_xscale("log", base=2)
    fig.suptitle(title)
    rep.figure(f"study-{name}", fig, f"{title}; completed cases only, failed ones marked × on the axis")


def studies_section(rep, binary, work, parallel):
    rep.add("## Studies", "")
    started = time.monotonic()
    results = {}
    for name in STUDIES:
        out = work / "studies" / name
        shutil.rmtree(out, ignore_errors=True)
        t0 = time.monotonic()
        cmd = [str(binary), "sweep", "--file", str(ROOT / "schema" / "studies" / f"{name}.json"), "--out", str(out), "--parallel", str(parallel)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        took = time.monotonic() - t0
        print(f"[validate] study {name}: exit {proc.returncode}, {took:.0f} s", file=sys.stderr)
        results[name] = (study_rows(out) if (out / "sweep.csv").exists() else [], took)
    took_all = time.monotonic() - started
    rep.add(
        "The studies of `schema/studies/` with `mantafsi sweep --file schema/studies/NAME.json "
        f"--out DIR --parallel {parallel}`; this part took {duration(took_all)}. C_T and η over "
        "the last complete cycle; 'thrust below p_v' as for the presets; in brackets the steps "
        "accepted at the coupling's iteration cap.",
        "",
    )
    for name in STUDIES:
        rows, took = results[name]
        rep.add(f"### `{name}` ({duration(took)})", "")
        if not rows:
            rep.add("The sweep wrote no table.", "")
            continue
        varied = [k for k in rows[0] if k.startswith("/")]
        # The heaving wing's response (tip/root amplitude and lag) is in each case's summary.
        wing = any(r["summary"].get("tipRootAmplitudeRatio") is not None for r in rows)
        rep.table(
            varied + ["status", "C_T", "η", "heave [m]", "mean force [N]", "thrust below p_v", "coupling it./step (at cap)"]
            + (["tip/root", "tip lag [deg]"] if wing else []) + ["failure"],
            [
                [r[k] for k in varied]
                + [r["status"]]
                + ([fmt(num(r, "CT")), fmt(num(r, "efficiency")), fmt(num(r, "heave_amplitude_m")), fmt(num(r, "mean_force_N")),
                    fmt((r["summary"].get("cavitation") or {}).get("lastCycleThrustShare"))]
                   if completed(r) else ["—"] * 5)
                + [f"{fmt(num(r, 'fsi_iterations_mean'), 2)} ({r.get('fsi_unconverged_steps', '—')})"]
                + ([fmt(r["summary"].get("tipRootAmplitudeRatio")), fmt(r["summary"].get("tipPhaseLagDeg"))] if wing else [])
                + [r.get("failure") or ""]
                for r in rows
            ],
        )
        if name == "stiffness":
            plot_fixed_free(rep, name, rows, "/structure/stiffnessFactor", "stiffness factor K_e [-]", "Stiffness study: C_T and η against K_e")
        elif name == "waveform":
            plot_fixed_free(rep, name, rows, "/motion/waveform", "waveform coefficient K_s [-]", "Waveform study: C_T and η against K_s")
        elif name == "mass-distribution":
            fins = fin_mass(binary)
            sel = sorted((fins * num(r, "/structure/finMassScale") / (1000.0 * num(r, "/structure/bodyMassScale")), num(r, "CT"), num(r, "efficiency")) for r in rows if completed(r))
            fig, ax = plt.subplots(figsize=(5.5, 3.8))
            ax.plot([s[0] for s in sel], [s[1] for s in sel], "o-", label="C_T")
            ax.plot([s[0] for s in sel], [s[2] for s in sel], "s--", label="η")
            ax.set_xlabel("mass ratio M_fins / M_body [-]")
            ax.set_ylabel("last cycle [-]")
            ax.set_title("Mass distribution (free body)")
            ax.grid(alpha=0.3)
            ax.legend()
            rep.figure("study-mass", fig, "Mass-distribution study: C_T and η against the mass ratio, free body")
        elif name.startswith("mesh-independence"):
            fixed = name.endswith("fixed-wake")
            sel = [(2 * num(r, "/geometry/mesh/chordwise") * num(r, "/geometry/mesh/spanwise"), num(r, "mean_force_N")) for r in rows if completed(r)]
            sel.sort()
            fig, ax = plt.subplots(figsize=(5.5, 3.8))
            ax.plot([s[0] for s in sel], [s[1] for s in sel], "o-")
            ax.set_xlabel("panels 2 N_x N_y")
            ax.set_ylabel("|mean force| [N]")
            ax.set_title("Mesh study" + (", near wake fixed" if fixed else "") + ": static robot at V = (1, 0, 0.2) m/s")
            ax.grid(alpha=0.3)
            rep.figure("study-mesh-fixed-wake" if fixed else "study-mesh", fig,
                       "Mesh study" + (" with the near wake fixed in metres (21 rows, the 5 x 20 core)" if fixed else "")
                       + ": magnitude of the settled mean force against the panel count")
        elif name == "heathcote-frequency":
            sel = sorted((num(r, "/motion/frequency"), num(r, "CT"), num(r, "efficiency"), r["summary"].get("tipRootAmplitudeRatio"), r["summary"].get("tipPhaseLagDeg")) for r in rows if completed(r))
            fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
            axes[0].plot([s[0] for s in sel], [s[1] for s in sel], "o-", label="C_T")
            axes[0].plot([s[0] for s in sel], [s[2] for s in sel], "s--", label="η")
            axes[0].set_ylabel("last cycle [-]")
            axes[0].legend()
            axes[1].plot([s[0] for s in sel], [s[3] if s[3] is not None else float("nan") for s in sel], "o-", label="tip/root amplitude")
            axes[1].set_ylabel("tip / root amplitude [-]")
            ax2 = axes[1].twinx()
            ax2.plot([s[0] for s in sel], [s[4] if s[4] is not None else float("nan") for s in sel], "s--", color="C1", label="tip phase lag")
            ax2.set_ylabel("tip phase lag [deg]")
            for ax in axes:
                ax.set_xlabel("frequency f [Hz]")
                ax.grid(alpha=0.3)
            fig.suptitle("Heaving wing: response against frequency")
            rep.figure("study-frequency", fig, "heathcote-frequency: C_T, η, tip/root amplitude and tip phase lag against f")
    return took_all


def fin_mass(binary):
    """Both fins' beam mass of manta-free, kg (the mass study's base)."""
    case = json.loads(subprocess.run([str(binary), "presets", "manta-free"], capture_output=True, text=True, check=True).stdout)
    halves = 2.0 if case["geometry"].get("symmetryPlane", True) else 1.0
    return halves * sum(b.get("mass", 0.0) for b in case["structure"]["beams"])


# --- main ---------------------------------------------------------------------------------


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="verification and presets only")
    parser.add_argument("--build-dir", type=pathlib.Path, default=ROOT / "build" / os.environ.get("MANTAFSI_PRESET", "release"))
    parser.add_argument("--work", type=pathlib.Path, default=None, help="where the runs go (default BUILD_DIR/validate)")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "docs", help="folder of validation.md")
    parser.add_argument("--parallel", type=int, default=2, help="cases of a study run at once")
    parser.add_argument("--presets", default=",".join(PRESETS), help="comma-separated presets to run (default: all)")
    parser.add_argument("--studies", default=",".join(STUDIES), help="comma-separated studies to run (default: all)")
    args = parser.parse_args()
    default_presets, default_studies = list(PRESETS), list(STUDIES)
    PRESETS[:] = [p for p in args.presets.split(",") if p]
    STUDIES[:] = [p for p in args.studies.split(",") if p]
    started_wall = float(os.environ.get("MANTAFSI_VALIDATE_STARTED", time.time()))
    load_start = os.getloadavg()[0]
    started = time.monotonic()
    binary = args.build_dir / "server" / "mantafsi"
    work = args.work or args.build_dir / "validate"
    work.mkdir(parents=True, exist_ok=True)
    build = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=ROOT, capture_output=True, text=True).stdout.strip() or "unknown"
    # The command as it selected the runs, so that a partial report says it is one.
    command = "./dev.sh validate" + (" --quick" if args.quick else "")
    if PRESETS != default_presets:
        command += f" --presets {','.join(PRESETS)}"
    if STUDIES != default_studies and not args.quick:
        command += f" --studies {','.join(STUDIES)}"
    rep = Report(args.out, build, command)

    tests, series = run_verification(args.build_dir, work)
    took_verification = time.monotonic() - started
    body = Report.__new__(Report)  # sections are written first, the summary goes on top
    body.__dict__ = dict(rep.__dict__, lines=[])
    verification_section(body, tests, series, took_verification)
    took_presets = presets_section(body, binary, work)
    if args.quick:
        body.add(
            "## Studies",
            "",
            "Not run at this level (`./dev.sh validate --quick`). `./dev.sh validate` runs the six "
            "studies of `schema/studies/` as well (the stiffness and waveform studies are 26 "
            "cases of two flapping cycles each) and adds their tables and curves here; that takes "
            "about an hour on 2 cores. Their last results are in the [README](../README.md#studies).",
            "",
        )
        took_studies = 0.0
    else:
        took_studies = studies_section(body, binary, work, args.parallel)
    total = time.monotonic() - started
    failed = [t for t in tests if t[1] != "passed"]
    rep.add(
        "# Validation report",
        "",
        f"<!-- Generated by `{command}` (tools/validate.py); do not edit by hand. -->",
        "",
        f"Build `{build}`, generated {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC by "
        f"`{command}` on {os.cpu_count()} cores ({cpu_name()}). It took {duration(time.time() - started_wall)} "
        f"in all, the build included: verification {duration(took_verification)}, presets "
        f"{duration(took_presets)}" + (f", studies {duration(took_studies)}" if not args.quick else "") + f"; the report's runs alone {duration(total)}. "
        f"Load average at the start {load_start:.1f}, at the end {os.getloadavg()[0]:.1f} "
        "(above the core count: other work shared the cores, and the wall times are longer than on an idle machine).",
        "",
        f"Verification tests run for the figures: {len(tests)}, failed: {len(failed)}. "
        "What the models are and where they stop working: [physics.md](physics.md).",
        "",
    )
    rep.lines += body.lines
    (args.out / "validation.md").write_text("\n".join(rep.lines).rstrip() + "\n")
    print(f"[validate] wrote {args.out / 'validation.md'} in {duration(total)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
