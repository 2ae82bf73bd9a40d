"""evaluate: deviation of driven runs from the expected straight line (paper Sec. IV, Table I).

Each run is ``--run "SCENARIO/MODE=PATH[,EST]"``: PATH is the driven trajectory
(a bag, read from --topic, default the ground truth; or a track_aruco CSV; or a
TUM file).  For every run: RMSE, MAE and MDev (max |e|) of the lateral deviation e
from the line (m, positive left), and the RMSE of the heading error w.r.t. the line
direction (rad).  The poses that count are those of the closed-loop Table I rule
(``metrics.table1_selection``): from --skip-start metres after the line's start to the
start of the aisle-end zone, the last --end-zone metres (both 1 m by default, the
navigator's aisle_end_zone); --no-clip keeps all poses.  Optionally an estimate (EST
file, or --est-topic in the bag) is compared with the trajectory at matching times:
position and yaw errors.
Writes a Table I style table (Markdown, optional CSV), optionally next to the
paper's numbers (--paper), and Fig. 6-7 style plots (--plot-dir).
"""

import csv
import io
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import metrics as M
from .bagio import PoseSeries
from .common import AtomicOutputs, float_list_type, make_parser, run_main
from .errors import InputError, UsageError
from .paper import paper_row as _paper_row
from .trajio import read_trajectory

PROG = "evaluate"


@dataclass
class Run:
    scenario: str
    mode: str
    path: str
    est_path: Optional[str] = None
    traj: Optional[PoseSeries] = None
    est: Optional[PoseSeries] = None
    mask: Optional[np.ndarray] = None
    result: Dict[str, float] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"{self.scenario} / {self.mode}"


def parse_run(spec: str) -> Run:
    if "=" not in spec:
        raise UsageError(f"--run {spec!r}: expected SCENARIO/MODE=PATH[,EST]")
    name, paths = spec.split("=", 1)
    scenario, _, mode = name.partition("/")
    if not scenario.strip() or not mode.strip() or not paths.strip():
        raise UsageError(f"--run {spec!r}: expected SCENARIO/MODE=PATH[,EST]")
    parts = paths.split(",")
    if len(parts) > 2:
        raise UsageError(f"--run {spec!r}: at most two paths (trajectory, estimate)")
    return Run(scenario.strip(), mode.strip(), parts[0], parts[1] if len(parts) == 2 else None)


def evaluate_run(run: Run, line, clip: bool, topic: str, est_topic: Optional[str], max_dt: float,
                 skip_start: float = 1.0, end_zone: float = 1.0) -> Run:
    """Reads a run and fills its metrics.  With ``clip``, only the poses selected by
    ``metrics.table1_selection`` (``skip_start`` and ``end_zone`` in m) count."""
    run.traj = read_trajectory(run.path, topic)
    xy = np.column_stack([run.traj.x, run.traj.y])
    if clip:
        run.mask = M.table1_selection(M.along_line(xy, line), M.line_length(line), end_zone, skip_start)
    else:
        run.mask = np.ones(len(xy), bool)
    if not run.mask.any():
        raise InputError(f"{run.path}: no pose projects onto the line {list(line)} between {skip_start:g} m "
                         f"after its start and {end_zone:g} m before its end "
                         "(check --line, --skip-start, --end-zone, or --no-clip)")
    yaw = run.traj.yaw[run.mask]
    run.result = M.line_metrics(xy[run.mask], None if np.isnan(yaw).all() else yaw, line)
    est_src = run.est_path or (run.path if (est_topic and run.path.endswith(".bag")) else None)
    if est_src:
        run.est = read_trajectory(est_src, est_topic)
        i, j = M.associate(run.est.t, run.traj.t, max_dt)
        if len(i) == 0:
            raise InputError(f"{run.label}: no estimate within {max_dt} s of a trajectory pose")
        pe = M.position_errors(np.column_stack([run.est.x[i], run.est.y[i]]),
                               np.column_stack([run.traj.x[j], run.traj.y[j]]))
        ye = M.wrap_angle(run.est.yaw[i] - run.traj.yaw[j])
        run.result.update({"est_n": int(len(i)), "pos_rmse": M.rmse(pe), "pos_max": M.mdev(pe),
                           "yaw_rmse": M.rmse(ye[np.isfinite(ye)]) if np.isfinite(ye).any() else math.nan})
    return run


def paper_row(run: Run) -> Optional[Tuple[float, float, float]]:
    """The paper's (RMSE, MAE, MDev) in m for a run's labels (composite_nav.tools.paper)."""
    return _paper_row(run.scenario, run.mode)


def format_table(runs: Sequence[Run], paper: bool) -> str:
    head = ["scenario", "mode", "RMSE (m)", "MAE (m)", "MDev (m)", "angular RMSE (rad)"]
    if any("pos_rmse" in r.result for r in runs):
        head += ["est. pos RMSE (m)", "est. yaw RMSE (rad)"]
    if paper:
        head += ["paper RMSE", "paper MAE", "paper MDev"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in runs:
        res = r.result
        cells = [r.scenario, r.mode, f"{res['rmse']:.4f}", f"{res['mae']:.4f}", f"{res['mdev']:.4f}",
                 f"{res['ang_rmse']:.4f}" if "ang_rmse" in res else "-"]
        if "est. pos RMSE (m)" in head:
            cells += [f"{res['pos_rmse']:.4f}" if "pos_rmse" in res else "-",
                      f"{res['yaw_rmse']:.4f}" if "yaw_rmse" in res else "-"]
        if paper:
            p = paper_row(r)
            cells += [f"{v:.4f}" for v in p] if p else ["-"] * 3
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def metrics_csv(runs: Sequence[Run]) -> str:
    keys = ["n", "rmse", "mae", "mdev", "mean", "ang_rmse", "ang_mae", "ang_max", "est_n", "pos_rmse", "pos_max", "yaw_rmse"]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["scenario", "mode", "path"] + keys)
    for r in runs:
        w.writerow([r.scenario, r.mode, r.path] + [r.result.get(k, "") for k in keys])
    return buf.getvalue()


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower() or "runs"


def plot_runs(runs: Sequence[Run], line, out_dir: Path, outs: AtomicOutputs, dpi: int = 110) -> List[Path]:
    """Fig. 6-7 style: trajectory vs the line, distance and angular deviation along the aisle,
    one figure set per scenario with all its runs overlaid."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    p0, d = M.as_line(line)
    L = M.line_length(line)
    for scenario in dict.fromkeys(r.scenario for r in runs):
        group = [r for r in runs if r.scenario == scenario]
        figs = {}
        fig, ax = plt.subplots(figsize=(9, 3.6))
        ax.plot([p0[0], p0[0] + d[0] * L], [p0[1], p0[1] + d[1] * L], "k--", lw=1.5, label="expected line")
        for r in group:
            ax.plot(r.traj.x, r.traj.y, lw=1.2, label=r.mode)
        ax.set_xlabel("x (m)"); ax.set_ylabel("y (m)"); ax.set_title(f"{scenario}: trajectory")
        ax.grid(True, alpha=0.3); ax.legend(fontsize=8)
        figs["trajectory"] = fig
        for key, ylabel, fn in (("distance", "lateral deviation (m)", lambda r, xy: M.lateral_deviation(xy, line)),
                                ("angular", "angular deviation (rad)", lambda r, xy: M.angular_deviation(r.traj.yaw, line))):
            fig, ax = plt.subplots(figsize=(9, 3.2))
            for r in group:
                xy = np.column_stack([r.traj.x, r.traj.y])
                s = M.along_line(xy, line)
                vals = fn(r, xy)
                if np.isfinite(vals).any():
                    ax.plot(s[r.mask], vals[r.mask], lw=1.2, label=r.mode)
            ax.axhline(0.0, color="k", lw=0.8)
            ax.set_xlabel("distance along the line (m)"); ax.set_ylabel(ylabel)
            ax.set_title(f"{scenario}: {key} deviation"); ax.grid(True, alpha=0.3); ax.legend(fontsize=8)
            figs[key] = fig
        for key, fig in figs.items():
            final = out_dir / f"{_slug(scenario)}_{key}.png"
            fig.tight_layout()
            fig.savefig(outs.path(final), format="png", dpi=dpi)
            plt.close(fig)
            written.append(final)
    return written


def build_parser():
    p = make_parser(PROG, __doc__.split("\n\n")[0])
    p.add_argument("--run", action="append", required=True, metavar="SCENARIO/MODE=PATH[,EST]",
                   help="a run (repeatable), e.g. 'strong light/fusion=run1.bag'")
    p.add_argument("--line", type=float_list_type(4), required=True, help="expected line x0,y0,x1,y1 (map, m)")
    p.add_argument("--topic", default="/ground_truth/odom", help="trajectory topic in bags")
    p.add_argument("--est-topic", help="estimate topic in bags (PoseWithCovarianceStamped, Odometry, PoseStamped)")
    p.add_argument("--max-dt", type=float, default=0.05, help="time association tolerance (s)")
    p.add_argument("--skip-start", type=float, default=1.0,
                   help="evaluate from this far after the line's start (m; the start transient)")
    p.add_argument("--end-zone", type=float, default=1.0,
                   help="and up to this far before its end (m; the navigator's aisle_end_zone)")
    p.add_argument("--no-clip", action="store_true", help="keep all poses, also beyond the ends of the line")
    p.add_argument("--paper", action="store_true", help="add the paper's Table I numbers")
    p.add_argument("--table-out", help="write the Markdown table here too")
    p.add_argument("--csv-out", help="write all metrics as CSV")
    p.add_argument("--plot-dir", help="folder for the PNG plots (must exist)")
    return p


def run(args) -> int:
    line = args.line
    try:
        M.as_line(line)
    except ValueError as exc:
        raise UsageError(f"--line: {exc}") from None
    for name in ("skip_start", "end_zone"):
        v = getattr(args, name)
        if not math.isfinite(v) or v < 0:
            raise UsageError(f"--{name.replace('_', '-')} must be finite and >= 0")
    runs = [evaluate_run(parse_run(s), line, not args.no_clip, args.topic, args.est_topic, args.max_dt,
                         args.skip_start, args.end_zone)
            for s in args.run]
    table = format_table(runs, args.paper)
    with AtomicOutputs() as outs:
        if args.table_out:
            Path(outs.path(args.table_out)).write_text(table)
        if args.csv_out:
            Path(outs.path(args.csv_out)).write_text(metrics_csv(runs))
        plots = []
        if args.plot_dir:
            out_dir = Path(args.plot_dir)
            if not out_dir.is_dir():
                raise UsageError(f"--plot-dir {out_dir} is not a folder")
            plots = plot_runs(runs, line, out_dir, outs)
    sys.stdout.write(table)
    for pth in plots:
        print(f"wrote {pth}")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    return run_main(PROG, lambda: run(args))


if __name__ == "__main__":
    sys.exit(main())
