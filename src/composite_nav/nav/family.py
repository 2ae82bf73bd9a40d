"""Closed-loop benchmark on the generated house family (composite_nav.sim.house_gen,
doc/HOUSE_FAMILY.md): the modes fusion / vision_only / laser_only in N generated houses x
the scenario kinds dry, strong_light, wet, dim, mixed.

Per run: RMSE / MAE / MDev of the lateral deviation (Table I's metrics), finished or not,
collisions, and how the run ended. Per (kind, house): the criterion "fusion within
max(1.5 mm, 15 %) of that run's better single mode" (the better of the single modes that
finished; fusion must finish and not collide). Per kind: mean RMSE per mode, and the
criterion "fusion mean <= better single-mode mean, and every house passes". Writes
<out>/family_runs.csv, <out>/family_kinds.csv and <out>/family.md.

    python -m composite_nav.nav.family [--houses 4] [--kinds dry,wet] [--jobs 2] [--out results/family]
    python -m composite_nav.nav.family --quick        # 1 house, kinds dry and wet, 5 m legs (a smoke run)
"""
from __future__ import annotations

import argparse
import csv
import math
import multiprocessing as mp
import os
import sys
import time
from typing import Dict, List, Optional, Sequence, Tuple

from composite_nav import _core
from composite_nav.sim.house_gen import KINDS, scenario_name

MODES = ("fusion", "vision_only", "laser_only")
SINGLE = ("vision_only", "laser_only")
ABS_TOL = 0.0015  # m: a fused run may be this much worse than its better single mode ...
REL_TOL = 0.15    # ... or this fraction of it, whichever is larger
DEFAULT_HOUSES = 4
FIRST_HOUSE = 100  # house seeds FIRST_HOUSE .. FIRST_HOUSE + N - 1 (0..99 are free for tuning)

RUN_FIELDS = ["kind", "house", "mode", "variant", "rmse_m", "mae_m", "mdev_m", "ang_rmse_rad", "finished",
              "route_done", "ended", "end_short_m", "collisions", "samples", "duration_s", "wall_s", "last_phase",
              "last_reason"]


def _one(job):
    from composite_nav.nav import closed_loop as cl
    kind, house, mode, variant, length, (nav, vis, loc) = job
    t0 = time.time()
    r = cl.run(cl.RunConfig(scenario_name(kind, house), mode, seed=house, variant=variant, length=length,
                            nav_overrides=dict(nav), vis_overrides=dict(vis), loc_overrides=dict(loc)))
    m = r.metrics
    row = {"kind": kind, "house": house, "mode": mode, "variant": variant, "rmse_m": m["rmse_m"], "mae_m": m["mae_m"],
           "mdev_m": m["mdev_m"], "ang_rmse_rad": m["ang_rmse_rad"], "finished": bool(r.finished),
           "route_done": bool(r.route_done), "ended": r.ended, "end_short_m": m["end_short_m"],
           "collisions": int(m["collisions"]), "samples": int(m["samples"]), "duration_s": m["duration_s"],
           "wall_s": time.time() - t0, "last_phase": r.last_phase, "last_reason": r.last_reason}
    # The trace for the pictures of the worst houses (a few hundred control ticks, float32).
    import numpy as np
    row["trace"] = {"xy": r.gt[:, :2].astype(np.float32), "yaw": r.gt[:, 2].astype(np.float32),
                    "along": r.along.astype(np.float32), "lateral": r.lateral.astype(np.float32),
                    "line": np.asarray(r.line, dtype=np.float32)}
    return job, row


def parse_overrides(values: Sequence[str], struct) -> List[Tuple[str, float]]:
    """NAME=VALUE strings as (name, number) pairs; ValueError names a malformed one or a name
    that ``struct`` (a core parameter struct) does not have."""
    out = []
    for kv in values:
        name, sep, value = kv.partition("=")
        try:
            out.append((name, float(value)))
        except ValueError:
            raise ValueError("wants NAME=VALUE with a number, got %r" % kv) from None
        if not sep or not hasattr(struct, name):
            raise ValueError("%s has no parameter %r" % (type(struct).__name__, name))
    return out


def _ok(r: Dict) -> bool:
    """A run that counts: finished, no collision, a finite RMSE."""
    return bool(r["finished"]) and int(r["collisions"]) == 0 and math.isfinite(float(r["rmse_m"]))


def run_verdict(fusion: Optional[Dict], singles: Sequence[Dict]) -> Tuple[bool, float, str]:
    """(pass, better single RMSE, why) for one house and kind.

    The better single mode is the lower RMSE of the single-mode runs that count (_ok); the
    fused run passes when it counts and its RMSE <= best + max(ABS_TOL, REL_TOL * best).
    No single mode counting: the fused run passes when it counts itself.
    """
    good = [float(s["rmse_m"]) for s in singles if _ok(s)]
    best = min(good) if good else float("nan")
    if fusion is None:
        return False, best, "no fusion run"
    if not _ok(fusion):
        why = "fusion did not finish" if not fusion["finished"] else (
            "fusion collided" if int(fusion["collisions"]) else "fusion RMSE not finite")
        return False, best, why
    if not good:
        return True, best, "no single mode finished"
    lim = best + max(ABS_TOL, REL_TOL * best)
    f = float(fusion["rmse_m"])
    return f <= lim, best, ("" if f <= lim else "fusion %.4f > %.4f (best single %.4f)" % (f, lim, best))


def aggregate(rows: List[Dict]) -> Tuple[List[Dict], List[Dict]]:
    """(per house-and-kind verdicts, per-kind summary) from the run rows.

    Per kind: for each mode the mean RMSE over its runs and how many finished; the better
    single-mode mean is the lower of the two single modes' means (a mode with an unfinished
    run is still averaged: its RMSE covers what it drove, and the count says so); the kind
    passes when the fusion mean <= that and every house passes run_verdict.
    """
    by = {(r["kind"], r["house"], r["mode"]): r for r in rows}
    houses = sorted({(r["kind"], r["house"]) for r in rows}, key=lambda kh: (KINDS.index(kh[0]) if kh[0] in KINDS
                                                                            else 99, kh[1]))
    per = []
    for kind, house in houses:
        f = by.get((kind, house, "fusion"))
        singles = [by[(kind, house, m)] for m in SINGLE if (kind, house, m) in by]
        ok, best, why = run_verdict(f, singles)
        per.append({"kind": kind, "house": house, "fusion_rmse_m": float(f["rmse_m"]) if f else float("nan"),
                    "best_single_rmse_m": best, "pass": ok, "why": why,
                    "excess": (float(f["rmse_m"]) / best - 1.0) if f and best and math.isfinite(best) else float("nan")})
    kinds = []
    for kind in [k for k in KINDS if any(p["kind"] == k for p in per)] + sorted(
            {p["kind"] for p in per} - set(KINDS)):
        s = {"kind": kind, "houses": sum(1 for p in per if p["kind"] == kind)}
        for m in MODES:
            rs = [r for r in rows if r["kind"] == kind and r["mode"] == m]
            vals = [float(r["rmse_m"]) for r in rs if math.isfinite(float(r["rmse_m"]))]
            s[m + "_mean_rmse_m"] = sum(vals) / len(vals) if vals else float("nan")
            s[m + "_finished"] = sum(1 for r in rs if r["finished"])
            s[m + "_collisions"] = sum(1 for r in rs if int(r["collisions"]) > 0)
            s[m + "_runs"] = len(rs)
        singles = [s[m + "_mean_rmse_m"] for m in SINGLE if math.isfinite(s[m + "_mean_rmse_m"])]
        s["best_single_mean_rmse_m"] = min(singles) if singles else float("nan")
        fm = s["fusion_mean_rmse_m"]
        s["mean_ok"] = bool(math.isfinite(fm) and (not singles or fm <= s["best_single_mean_rmse_m"]))
        s["houses_passed"] = sum(1 for p in per if p["kind"] == kind and p["pass"])
        s["pass"] = s["mean_ok"] and s["houses_passed"] == s["houses"]
        kinds.append(s)
    return per, kinds


def format_report(rows: List[Dict], per: List[Dict], kinds: List[Dict]) -> str:
    out = ["| kind | houses | fusion mean RMSE m (finished) | vision_only | laser_only | better single | "
           "fusion mean <= better | houses within max(1.5 mm, 15 %) | criterion |",
           "|---|---|---|---|---|---|---|---|---|"]

    def cell(s, m):
        return "%.4f (%d/%d)" % (s[m + "_mean_rmse_m"], s[m + "_finished"], s[m + "_runs"]) + (
            ", %d collided" % s[m + "_collisions"] if s[m + "_collisions"] else "")
    for s in kinds:
        out.append("| %s | %d | %s | %s | %s | %.4f | %s | %d/%d | %s |" % (
            s["kind"], s["houses"], cell(s, "fusion"), cell(s, "vision_only"), cell(s, "laser_only"),
            s["best_single_mean_rmse_m"], "yes" if s["mean_ok"] else "NO", s["houses_passed"], s["houses"],
            "met" if s["pass"] else "NOT met"))
    out += ["", "Per house (RMSE m; * = did not finish):", "",
            "| kind | house | fusion | vision_only | laser_only | verdict |", "|---|---|---|---|---|---|"]
    by = {(r["kind"], r["house"], r["mode"]): r for r in rows}
    for p in per:
        cells = []
        for m in MODES:
            r = by.get((p["kind"], p["house"], m))
            cells.append("" if r is None else "%.4f%s" % (float(r["rmse_m"]), "" if r["finished"] else "*"))
        out.append("| %s | %d | %s | %s |" % (p["kind"], p["house"], " | ".join(cells),
                                              "pass" if p["pass"] else "FAIL: " + p["why"]))
    worst = sorted([p for p in per if math.isfinite(p["excess"])], key=lambda p: -p["excess"])[:5]
    if worst:
        out += ["", "Worst houses (fusion RMSE / better single - 1): " + ", ".join(
            "%s:%d %+.0f %%" % (p["kind"], p["house"], 100 * p["excess"]) for p in worst)]
    stopped = [r for r in rows if not r["finished"]]
    if stopped:
        out += ["", "Runs that did not finish:", ""]
        for r in stopped:
            out.append("- %s:%d %s: ended %s, %.2f m short, last phase %s: %s" % (
                r["kind"], r["house"], r["mode"], r["ended"], float(r["end_short_m"]), r["last_phase"],
                r["last_reason"]))
    return "\n".join(out)


def worst_houses(per: List[Dict], k: int) -> List[Dict]:
    """The k (kind, house) verdicts with the largest fused excess over the better single
    mode, failures first (a fused run that did not finish counts as worst)."""
    def key(p):
        e = p["excess"]
        return (bool(p["pass"]), -(e if math.isfinite(e) else math.inf))
    return sorted(per, key=key)[:max(0, k)]


def pictures(rows: List[Dict], per: List[Dict], k: int, out_dir: str) -> List[str]:
    """For the k worst houses (worst_houses): <out>/worst_<kind>_<house>.png, the three modes'
    trajectories (ground truth) and lateral deviations along the aisle, and
    <out>/worst_<kind>_<house>_frame.jpg, the camera frame at the fused run's largest
    deviation (rendered at that ground-truth pose after 1 s of auto-exposure settling), with
    what the vision made of it. Runs without a trace are skipped. Returns the paths written."""
    import cv2
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from composite_nav.nav import closed_loop as cl
    from composite_nav.sim import Simulator, load_scenario

    by = {(r["kind"], r["house"], r["mode"]): r for r in rows}
    paths = []
    for p in worst_houses(per, k):
        kind, house = p["kind"], p["house"]
        runs = [(m, by[(kind, house, m)]) for m in MODES if (kind, house, m) in by and "trace" in by[(kind, house, m)]]
        if not runs:
            continue
        fig, ax = plt.subplots(2, 1, figsize=(9, 7))
        line = runs[0][1]["trace"]["line"]
        ax[0].plot(line[:, 0], line[:, 1], "k--", lw=1.2, label="expected line (first aisle)")
        for m, r in runs:
            tr = r["trace"]
            lab = "%s %.1f mm%s" % (m, 1e3 * float(r["rmse_m"]), "" if r["finished"] else " (not finished)")
            ax[0].plot(tr["xy"][:, 0], tr["xy"][:, 1], lw=1.0, label=lab)
            ok = np.isfinite(tr["along"]) & np.isfinite(tr["lateral"])
            ax[1].plot(tr["along"][ok], 100 * tr["lateral"][ok], ".", ms=2, label=lab)
        ax[0].set_title("%s house %d: %s" % (kind, house, "within the bound" if p["pass"] else "FAIL: " + p["why"]))
        ax[0].set_xlabel("x (m)")
        ax[0].set_ylabel("y (m)")
        ax[0].set_aspect("equal", adjustable="datalim")
        ax[0].legend(fontsize=7)
        ax[1].set_xlabel("distance along the aisle leg (m)")
        ax[1].set_ylabel("lateral deviation (cm)")
        ax[1].axhline(0, color="k", lw=0.5)
        ax[1].grid(alpha=0.3)
        ax[1].legend(fontsize=7)
        fig.tight_layout()
        path = os.path.join(out_dir, "worst_%s_%d.png" % (kind, house))
        fig.savefig(path + ".tmp.png", dpi=90)
        os.replace(path + ".tmp.png", path)
        plt.close(fig)
        paths.append(path)
        # The frame at the fused run's largest deviation (else the first run's).
        tr = dict(runs)["fusion"]["trace"] if "fusion" in dict(runs) else runs[0][1]["trace"]
        lat = np.where(np.isfinite(tr["lateral"]), np.abs(tr["lateral"]), -1.0)
        i = int(np.argmax(lat))
        if lat[i] < 0:
            continue
        sc = load_scenario(scenario_name(kind, house))
        sim = Simulator(sc, seed=house)
        pose = (float(tr["xy"][i, 0]), float(tr["xy"][i, 1]), float(tr["yaw"][i]))
        for _ in range(30):
            sim.render_camera(pose)
        img = np.ascontiguousarray(sim.render_camera(pose))
        leg = sim.route[0]
        r = _core.VisionPipeline(cl.vision_params(runs[0][1]["variant"], leg), cl._camera(sim)).process(img)
        txt = ["%s house %d, %.1f m along: true deviation %+.1f cm" % (kind, house, float(tr["along"][i]),
                                                                        100 * float(tr["lateral"][i])),
               "vision: %s, offset %+.1f cm, reliability %.2f" % (
                   "valid" if r.valid else "invalid (%s)" % r.reason, 100 * r.lateral_offset, r.reliability)]
        for j, t in enumerate(txt):
            cv2.putText(img, t, (8, 20 + 20 * j), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(img, t, (8, 20 + 20 * j), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
        fpath = os.path.join(out_dir, "worst_%s_%d_frame.jpg" % (kind, house))
        cv2.imwrite(fpath + ".tmp.jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 85])
        os.replace(fpath + ".tmp.jpg", fpath)
        paths.append(fpath)
    return paths


def _write_csv(path: str, rows: List[Dict], fields: List[str]) -> None:
    with open(path + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("%.6f" % v if isinstance(v, float) else v) for k, v in r.items()})
    os.replace(path + ".tmp", path)


def read_runs(path: str) -> List[Dict]:
    """The run rows of a family_runs.csv, typed as the benchmark makes them (no traces)."""
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            missing = [k for k in RUN_FIELDS if k not in r]
            if missing:
                raise ValueError("%s: not a family_runs.csv (no column %s)" % (path, ", ".join(missing)))
            row = dict(r)
            row["house"] = int(r["house"])
            for k in ("rmse_m", "mae_m", "mdev_m", "ang_rmse_rad", "end_short_m", "duration_s", "wall_s"):
                row[k] = float(r[k])
            for k in ("collisions", "samples"):
                row[k] = int(r[k])
            for k in ("finished", "route_done"):
                if r[k] not in ("True", "False"):
                    raise ValueError("%s: %s = %r is not True / False" % (path, k, r[k]))
                row[k] = r[k] == "True"
            rows.append(row)
    return rows


def merge(dirs: Sequence[str]) -> List[Dict]:
    """The run rows of earlier benchmark outputs, one list; a (kind, house, mode) run twice is an error."""
    rows, seen = [], {}
    for d in dirs:
        for r in read_runs(os.path.join(d, "family_runs.csv")):
            key = (r["kind"], r["house"], r["mode"])
            if key in seen:
                raise ValueError("%s house %d %s is in both %s and %s" % (key[0], key[1], key[2], seen[key], d))
            seen[key] = d
            rows.append(r)
    rows.sort(key=lambda r: (KINDS.index(r["kind"]) if r["kind"] in KINDS else 99, r["house"],
                             MODES.index(r["mode"]) if r["mode"] in MODES else 99))
    return rows


def _write_outputs(out: str, rows: List[Dict], per: List[Dict], summary: List[Dict]) -> None:
    _write_csv(os.path.join(out, "family_runs.csv"), rows, RUN_FIELDS)
    kfields = ["kind", "houses"] + [m + s for m in MODES for s in ("_mean_rmse_m", "_finished", "_runs",
                                                                   "_collisions")] + [
        "best_single_mean_rmse_m", "mean_ok", "houses_passed", "pass"]
    _write_csv(os.path.join(out, "family_kinds.csv"), summary, kfields)
    _write_csv(os.path.join(out, "family_houses.csv"), per,
               ["kind", "house", "fusion_rmse_m", "best_single_rmse_m", "excess", "pass", "why"])


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--houses", type=int, default=DEFAULT_HOUSES, help="number of generated houses")
    ap.add_argument("--first", type=int, default=FIRST_HOUSE, help="first house seed")
    ap.add_argument("--kinds", default=",".join(KINDS), help="comma list of kinds")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--variant", default="improved", choices=("improved", "paper"))
    ap.add_argument("--length", type=float, default=None, help="truncate to the first leg, this long (m)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="results/family")
    ap.add_argument("--quick", action="store_true", help="1 house, kinds dry and wet, 5 m legs")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--nav", action="append", default=[], metavar="NAME=VALUE",
                    help="navigator parameter override for every run (repeatable), e.g. noise_estimation=1")
    ap.add_argument("--vision", action="append", default=[], metavar="NAME=VALUE",
                    help="vision parameter override for every run (repeatable), e.g. decimation=2")
    ap.add_argument("--loc", action="append", default=[], metavar="NAME=VALUE",
                    help="localizer parameter override for every run (repeatable), e.g. likelihood_power=0.3")
    ap.add_argument("--pictures", type=int, default=3, metavar="K",
                    help="trajectory plot and camera frame of the K worst houses (0: none)")
    ap.add_argument("--merge", nargs="+", default=None, metavar="DIR",
                    help="run nothing: aggregate the family_runs.csv of earlier outputs (e.g. houses 100-111 "
                         "and 112-123 run separately) into --out")
    a = ap.parse_args(argv)
    if a.merge:
        try:
            rows = merge(a.merge)
        except (OSError, ValueError) as e:
            ap.error("--merge: %s" % e)
        os.makedirs(a.out, exist_ok=True)
        per, summary = aggregate(rows)
        _write_outputs(a.out, rows, per, summary)
        rep = format_report(rows, per, summary)
        head = "Merged %d runs from %s.\n\n" % (len(rows), ", ".join(a.merge))
        with open(os.path.join(a.out, "family.md"), "w") as f:
            f.write(head + rep + "\n")
        print(head + rep)
        print("wrote %s/family_runs.csv, family_kinds.csv, family_houses.csv, family.md" % a.out)
        return 0
    kinds = [k for k in a.kinds.split(",") if k]
    modes = [m for m in a.modes.split(",") if m]
    for k in kinds:
        if k not in KINDS:
            ap.error("unknown kind %r (kinds: %s)" % (k, ", ".join(KINDS)))
    for m in modes:
        if m not in MODES:
            ap.error("unknown mode %r" % m)
    overrides = []
    for flag, values, struct in (("--nav", a.nav, _core.NavigationParams()), ("--vision", a.vision, _core.VisionParams()),
                                 ("--loc", a.loc, _core.LocalizerParams())):
        try:
            overrides.append(tuple(parse_overrides(values, struct)))
        except ValueError as e:
            ap.error("%s: %s" % (flag, e))
    houses, length = a.houses, a.length
    if a.quick:
        houses, kinds, length = 1, ["dry", "wet"], 5.0 if a.length is None else a.length
    jobs = [(k, h, m, a.variant, length, tuple(overrides)) for k in kinds for h in range(a.first, a.first + houses)
            for m in modes]
    # the slow (rendering) runs first so the two workers end together
    jobs.sort(key=lambda j: j[2] == "laser_only")
    os.makedirs(a.out, exist_ok=True)
    from tqdm import tqdm
    t0 = time.time()
    rows = []
    ctx = mp.get_context("fork")
    with ctx.Pool(max(1, a.jobs)) as pool:
        for job, row in tqdm(pool.imap_unordered(_one, jobs), total=len(jobs), desc="family runs",
                             disable=a.no_progress):
            rows.append(row)
    order = {(k, h, m): i for i, (k, h, m, *_) in enumerate(
        sorted(jobs, key=lambda j: (KINDS.index(j[0]), j[1], MODES.index(j[2]))))}
    rows.sort(key=lambda r: order[(r["kind"], r["house"], r["mode"])])
    per, summary = aggregate(rows)
    _write_outputs(a.out, rows, per, summary)
    rep = format_report(rows, per, summary)
    head = "Generated houses %d..%d, kinds %s, modes %s, variant %s%s%s; %.0f s on %d processes.\n\n" % (
        a.first, a.first + houses - 1, ",".join(kinds), ",".join(modes), a.variant,
        "".join(", %s=%g" % kv for group in overrides for kv in group),
        ", first leg cut to %.1f m" % length if length else "", time.time() - t0, a.jobs)
    pics = pictures(rows, per, a.pictures, a.out) if a.pictures > 0 else []
    if pics:
        rep += "\n\nPictures of the worst houses: " + ", ".join(os.path.basename(p) for p in pics)
    with open(os.path.join(a.out, "family.md"), "w") as f:
        f.write(head + rep + "\n")
    print(head + rep)
    print("wrote %s/family_runs.csv, family_kinds.csv, family_houses.csv, family.md" % a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
