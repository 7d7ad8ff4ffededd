"""``manikin study ik``: the paper's IK study, reproduced and measured.

For each method (the paper's three, ``vector``, ``jacobian_transpose``, ``ccd``, plus ``dls`` and
``fabrik``) it measures iterations, time and success as functions of

- the chain's DOF: chains of the LOA2 humanoid (``manikin.models.humanoid()``) from a 3-joint arm
  (shoulder, elbow, wrist, effector at the knuckles) to a spine-to-fingertip chain (vl5 to the
  middle fingertip), each anchored at its base joint's parent;
- the requested precision (1e-2 to 1e-6 m) on one chain;
- the target distance: ``near`` (FK of the start pose moved by ~0.1 rad per axis), ``far`` (FK
  of a random pose inside the limits) and ``out`` of reach (1.25 × the chain's reach from its
  base, in the direction of a far target);

and how the error falls pass by pass (the paper's claim that the simple and CCD methods change
the pose at once while the Jacobian method changes it after a pass over the chain). It writes PNG
plots (matplotlib, Agg) and ``ik-study.md`` into ``--out`` (default ``docs``; images in
``<out>/img``). ``--quick`` runs a tiny grid to check the pipeline.

Success: reachable targets, the FK error of the returned pose (checked here, not taken from the
solver) below the requested tolerance with every joint inside its limits; out of reach, the final
error within 1 mm of the best error any method reached for that target (the closest reachable
point, which no method is told).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .._machine import summary

METHODS = ("vector", "jacobian_transpose", "ccd", "dls", "fabrik")
PAPER_METHODS = ("vector", "jacobian_transpose", "ccd")
TOLERANCES = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
DISTANCES = ("near", "far", "out")
EFFECTOR = "effector"
INTERACTIVE_S = 1.0 / 30.0  # one frame at 30 Hz

# The chains, as (label, base joint, last joint, effector spec). Effector spec: a joint whose
# rest position is the effector point, or "end" for the last joint's end site / bone.
_ARM = ["l_shoulder", "l_elbow", "l_radiocarpal"]
_CLAVICLE = ["l_sternoclavicular", "l_acromioclavicular"]
_UPPER_SPINE = ["vt10", "vt6", "vt1"]
_LOWER_SPINE = ["vl5", "vl3", "vl1"]
_FINGER = ["l_carpometacarpal_3", "l_metacarpophalangeal_3", "l_carpal_proximal_interphalangeal_3",
           "l_carpal_distal_interphalangeal_3"]
CHAINS = (
    ("arm", _ARM, "l_metacarpophalangeal_3"),
    ("clavicle + arm", _CLAVICLE + _ARM, "l_metacarpophalangeal_3"),
    ("upper spine + arm", _UPPER_SPINE + _CLAVICLE + _ARM, "l_metacarpophalangeal_3"),
    ("spine + arm", _LOWER_SPINE + _UPPER_SPINE + _CLAVICLE + _ARM, "l_metacarpophalangeal_3"),
    ("spine to fingertip", _LOWER_SPINE + _UPPER_SPINE + _CLAVICLE + _ARM + _FINGER, "end"),
)
PRECISION_CHAIN = "clavicle + arm"
DISTANCE_CHAIN = "spine + arm"
PASSES = (1, 2, 3, 5, 8, 13, 20, 35, 60, 100)


# ---- chains -----------------------------------------------------------------------------------
@dataclass
class Chain:
    label: str
    skeleton: object
    reach: float
    base_position: np.ndarray
    dof: int
    joints: int


def chain_skeleton(skeleton, names: list[str], effector: str, label: str = "") -> Chain:
    """An anchored chain cut out of ``skeleton``: a fixed root at the rest pose of the first
    joint's parent, the joints ``names`` (kinds, limits, rest rotations, twist axes kept) and a
    fixed joint ``"effector"`` at ``effector`` (a joint name, or ``"end"`` for the last joint's
    end site, else 2 cm along its bone)."""
    from ..kinematics import forward_kinematics
    from ..skeleton import Joint, Skeleton

    for a, b in zip(names, names[1:], strict=False):
        if skeleton.joint(b).parent != a:
            raise ValueError(f"{b!r} is not a child of {a!r}")
    pose = skeleton.rest_pose()
    wr, wp = forward_kinematics(skeleton, pose.rotations, pose.root_position)
    parent = skeleton.joint(names[0]).parent
    ip = skeleton.index(parent)
    joints = [Joint("anchor", None, tuple(wp[ip]), kind="fixed", rest=tuple(wr[ip]))]
    for k, name in enumerate(names):
        i = skeleton.index(name)
        j = skeleton.joint(name)
        joints.append(replace(j, parent="anchor" if k == 0 else names[k - 1],
                              twist_axis=tuple(skeleton.twist_axes[i])))
    last = names[-1]
    il = skeleton.index(last)
    if effector == "end":
        sites = [s for s in skeleton.end_sites if s.parent == last]
        if sites:
            off = np.asarray(sites[0].offset, float)
        else:  # continue the last bone by 2 cm
            d = np.asarray(skeleton.joint(last).offset, float)
            off = 0.02 * d / max(np.linalg.norm(d), 1e-12)
    else:
        off = np.asarray(skeleton.joint(effector).offset, float)
        if skeleton.joint(effector).parent != last:
            # the effector point is further down: express its rest position in last's frame
            from ..rotations.quaternion import quat_apply, quat_conjugate

            off = quat_apply(quat_conjugate(wr[il]), wp[skeleton.index(effector)] - wp[il])
    joints.append(Joint(EFFECTOR, last, tuple(off), kind="fixed"))
    sk = Skeleton(tuple(joints), (), f"{skeleton.name} {label}".strip())
    rest = sk.rest_positions()
    reach = float(np.sum(np.linalg.norm(np.diff(rest[1:], axis=0), axis=1)))
    return Chain(label, sk, reach, rest[1].copy(), sk.dof, len(names))


def study_chains(skeleton) -> list[Chain]:
    out = []
    for label, names, eff in CHAINS:
        if all(n in skeleton for n in names) and (eff == "end" or eff in skeleton):
            out.append(chain_skeleton(skeleton, names, eff, label))
    return out


# ---- targets ----------------------------------------------------------------------------------
@dataclass
class Targets:
    distance: str
    positions: np.ndarray  # (N, 3)


def effector_positions(sk, rotations) -> np.ndarray:
    from ..kinematics import forward_kinematics

    _, wp = forward_kinematics(sk, rotations, sk.offsets[0])
    return wp[..., sk.index(EFFECTOR), :]


def start_rotations(chain: Chain) -> np.ndarray:
    """The start pose: every per-axis angle moved from rest a fifth of the way toward the middle
    of its range (the elbow flexed 15 degrees, the arm slightly off the body), so that no chain
    starts on the straight-arm singularity; then projected onto the limits."""
    from ..constraints import (
        MODE_EULER,
        coordinates_from_rotations,
        joint_modes,
        project_rotations,
        rotations_from_coordinates,
    )

    sk = chain.skeleton
    c = coordinates_from_rotations(sk, sk.rest_rotations)
    modes, _ = joint_modes(sk)
    for j in range(len(sk)):
        n = int(sk.n_axes[j])
        if modes[j] == MODE_EULER and n:
            mid = 0.5 * (np.clip(sk.lower[j, :n], -np.pi, np.pi)
                         + np.clip(sk.upper[j, :n], -np.pi, np.pi))
            c[j, :n] += 0.2 * (mid - c[j, :n])
    return project_rotations(sk, rotations_from_coordinates(sk, c))[0]


def make_targets(chain: Chain, distance: str, n: int, seed: int) -> Targets:
    from ..constraints import (
        coordinates_from_rotations,
        project_rotations,
        random_rotations,
        rotations_from_coordinates,
    )

    sk = chain.skeleton
    rng = np.random.default_rng(seed)
    if distance == "near":
        c = coordinates_from_rotations(sk, start_rotations(chain))
        c = c + rng.normal(scale=0.1, size=(n, *c.shape))
        rot, _ = project_rotations(sk, rotations_from_coordinates(sk, c))
        return Targets(distance, effector_positions(sk, rot))
    far = effector_positions(sk, random_rotations(sk, n, seed=rng))
    if distance == "far":
        return Targets(distance, far)
    d = far - chain.base_position
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    return Targets(distance, chain.base_position + 1.25 * chain.reach * d)


# ---- running ----------------------------------------------------------------------------------
@dataclass
class Cell:
    method: str
    chain: str
    dof: int
    distance: str
    tolerance: float
    times: list = field(default_factory=list)  # wall clock (s)
    cpu: list = field(default_factory=list)  # thread CPU time (s): immune to other load
    iterations: list = field(default_factory=list)
    errors: list = field(default_factory=list)
    inside: list = field(default_factory=list)
    ok: list = field(default_factory=list)
    failures: str = ""

    @property
    def median_ms(self):
        return 1e3 * float(np.median(self.times)) if self.times else math.nan

    @property
    def p95_ms(self):
        return 1e3 * float(np.percentile(self.times, 95)) if self.times else math.nan

    @property
    def cpu_p95_ms(self):
        return 1e3 * float(np.percentile(self.cpu, 95)) if self.cpu else math.nan

    @property
    def cpu_median_ms(self):
        return 1e3 * float(np.median(self.cpu)) if self.cpu else math.nan

    @property
    def median_iterations(self):
        return float(np.median(self.iterations)) if self.iterations else math.nan

    @property
    def success(self):
        return 100.0 * float(np.mean(self.ok)) if self.ok else math.nan


def _solve(sk, start_pose, target, method, tolerance, max_iterations):
    import manikin

    kw = {"tolerance": tolerance}
    if max_iterations is not None:  # exactly k iterations: no nudges, no restarts
        kw.update(max_iterations=max_iterations, nudges=0, restarts=0)
    return manikin.solve_ik(sk, start_pose, {EFFECTOR: manikin.Target(position=target)},
                            method=method, **kw)


def run_cell(chain: Chain, targets: Targets, method: str, tolerance: float,
             max_iterations: int | None = None) -> Cell:
    from ..constraints import within_limits
    from ..skeleton import Pose

    sk = chain.skeleton
    start = Pose(start_rotations(chain), sk.offsets[0].copy(), None)
    cell = Cell(method, chain.label, chain.dof, targets.distance, tolerance)
    try:
        _solve(sk, start, targets.positions[0], method, tolerance, max_iterations)  # warm up
    except Exception as exc:  # a method that is missing or broken: record, do not stop
        cell.failures = f"{type(exc).__name__}: {exc}"
        return cell
    for p in targets.positions:
        t0, c0 = time.perf_counter(), time.thread_time()
        res = _solve(sk, start, p, method, tolerance, max_iterations)
        cell.times.append(time.perf_counter() - t0)
        cell.cpu.append(time.thread_time() - c0)
        cell.iterations.append(int(res.iterations))
        err = float(np.linalg.norm(effector_positions(sk, res.pose.rotations) - p))
        cell.errors.append(err)
        inside = bool(np.all(within_limits(sk, res.pose.rotations, atol=1e-6)))
        cell.inside.append(inside)
        cell.ok.append(err <= tolerance * (1 + 1e-9) and inside)
    return cell


def _judge_out_of_reach(cells: list[Cell]) -> None:
    """Out of reach: success = within 1 mm of the best error any method reached (and inside)."""
    groups: dict[tuple, list[Cell]] = {}
    for c in cells:
        if c.distance == "out" and c.errors:
            groups.setdefault((c.chain, c.tolerance), []).append(c)
    for group in groups.values():
        best = np.min(np.array([c.errors for c in group]), axis=0)
        for c in group:
            c.ok = [bool(e <= b + 1e-3 and ins)
                    for e, b, ins in zip(c.errors, best, c.inside, strict=True)]


@dataclass
class Study:
    chains: list
    dof_cells: list
    precision_cells: list
    passes: dict  # method -> (passes, median error)
    n: int
    quick: bool
    seconds: float = 0.0
    precision_chain: str = PRECISION_CHAIN
    passes_chain: str = DISTANCE_CHAIN


def run_study(n: int = 30, quick: bool = False, seed: int = 3, log=None) -> Study:
    from .. import models

    t_start = time.perf_counter()
    log = log or (lambda *a: None)
    human = models.humanoid(loa=2)
    chains = study_chains(human)
    if not chains:
        raise RuntimeError("the LOA2 humanoid has none of the study's chains")
    methods = METHODS
    cap = None
    if quick:  # a pipeline check: two short chains, 100 iterations at most
        chains = chains[:2]
        cap = 100
    by_label = {c.label: c for c in chains}
    dof_cells = []
    for chain in chains:
        for distance in DISTANCES:
            targets = make_targets(chain, distance, n, seed)
            for method in methods:
                cell = run_cell(chain, targets, method, 1e-4, cap)
                dof_cells.append(cell)
                log(f"{chain.label} ({chain.dof} DOF) {distance} {method}: "
                    f"{cell.success:.0f} % in {cell.median_ms:.2f} ms, "
                    f"{cell.median_iterations:.0f} it {cell.failures}")
    _judge_out_of_reach(dof_cells)
    pchain = by_label.get(PRECISION_CHAIN, chains[0])
    tolerances = (1e-2, 1e-4) if quick else TOLERANCES
    precision_cells = []
    targets = make_targets(pchain, "far", n, seed + 1)
    for tol in tolerances:
        for method in methods:
            cell = run_cell(pchain, targets, method, tol, cap)
            precision_cells.append(cell)
            log(f"precision {tol:g} {method}: {cell.success:.0f} % in {cell.median_ms:.2f} ms, "
                f"{cell.median_iterations:.0f} it {cell.failures}")
    # error after k passes (max_iterations = k, tolerance below reach)
    dchain = by_label.get(DISTANCE_CHAIN, chains[-1])
    targets = make_targets(dchain, "far", max(3, n // 3), seed + 2)
    passes = {}
    start = effector_positions(dchain.skeleton, start_rotations(dchain))
    start_error = float(np.median(np.linalg.norm(targets.positions - start, axis=1)))
    ks = PASSES[:4] if quick else PASSES
    for method in methods:
        med = []
        for k in ks:
            cell = run_cell(dchain, targets, method, 1e-9, max_iterations=k)
            if cell.failures:
                break
            med.append(float(np.median(cell.errors)))
        if med:
            passes[method] = ([0, *ks[:len(med)]], [start_error, *med])
    return Study(chains, dof_cells, precision_cells, passes, n, quick,
                 time.perf_counter() - t_start, pchain.label, dchain.label)


# ---- plots ------------------------------------------------------------------------------------
_STYLE = {"vector": ("tab:blue", "o"), "jacobian_transpose": ("tab:orange", "s"),
          "ccd": ("tab:green", "^"), "dls": ("tab:red", "D"), "fabrik": ("tab:purple", "v")}
_DIST_LINE = {"near": ":", "far": "-", "out": "--"}


def _metric_axes(fig_title, xlabel, logx=False):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, ylabel in zip(axes, ("median iterations", "median CPU time per solve (ms)",
                                 "success (%)"), strict=True):
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if logx:
            ax.set_xscale("log")
    axes[0].set_yscale("log")
    axes[1].set_yscale("log")
    axes[2].set_ylim(-3, 103)
    fig.suptitle(fig_title)
    return fig, axes


def _plot_metrics(axes, x, cells, kw) -> None:
    """One curve of cells on each of the three metric axes (iterations, CPU time, success)."""
    axes[0].plot(x, [max(c.median_iterations, 0.8) for c in cells], **kw)
    axes[1].plot(x, [c.cpu_median_ms for c in cells], **kw)
    axes[2].plot(x, [c.success for c in cells], **kw)


def _save_metrics(fig, axes, path: Path) -> Path:
    """The interactive budget line and the legend added, ``fig`` written to ``path``, closed."""
    import matplotlib.pyplot as plt

    axes[1].axhline(1e3 * INTERACTIVE_S, color="grey", lw=0.8)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_study(study: Study, img: Path) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img.mkdir(parents=True, exist_ok=True)
    files = {}
    # 1. DOF
    fig, axes = _metric_axes("IK vs chain DOF (LOA2 humanoid chains, tolerance 1e-4 m; "
                             "dotted near, solid far, dashed out of reach)", "chain DOF")
    for method in METHODS:
        color, marker = _STYLE[method]
        for distance in DISTANCES:
            cells = sorted((c for c in study.dof_cells if c.method == method
                            and c.distance == distance and c.times), key=lambda c: c.dof)
            if not cells:
                continue
            x = [c.dof for c in cells]
            kw = dict(color=color, marker=marker, linestyle=_DIST_LINE[distance],
                      label=method if distance == "far" else None)
            _plot_metrics(axes, x, cells, kw)
    files["dof"] = _save_metrics(fig, axes, img / "ik-study-dof.png")
    # 2. precision
    fig, axes = _metric_axes(f"IK vs requested precision ({study.precision_chain}, far targets)",
                             "tolerance (m)", logx=True)
    for method in METHODS:
        color, marker = _STYLE[method]
        cells = sorted((c for c in study.precision_cells if c.method == method and c.times),
                       key=lambda c: c.tolerance)
        if not cells:
            continue
        x = [c.tolerance for c in cells]
        kw = dict(color=color, marker=marker, label=method)
        _plot_metrics(axes, x, cells, kw)
    for ax in axes:
        ax.invert_xaxis()
    files["precision"] = _save_metrics(fig, axes, img / "ik-study-precision.png")
    # 3. error per pass
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for method, (ks, med) in study.passes.items():
        color, marker = _STYLE[method]
        ax.plot(ks[1:], np.maximum(med[1:], 1e-12), color=color, marker=marker, label=method)
    if study.passes:
        start_error = next(iter(study.passes.values()))[1][0]
        ax.axhline(start_error, color="grey", lw=0.8, ls="--", label="at the start")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("iterations allowed (passes over the chain)")
    ax.set_ylabel("median effector error (m)")
    ax.set_title(f"Error after k passes ({study.passes_chain}, far targets)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    files["passes"] = img / "ik-study-passes.png"
    fig.savefig(files["passes"], dpi=90)
    plt.close(fig)
    return files


# ---- the report -------------------------------------------------------------------------------
def _table(headers, rows) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def _fmt_ms(x):
    if not math.isfinite(x):
        return "n/a"
    return f"{x:.3f}" if x < 1 else f"{x:.1f}"


def _cell_row(c: Cell, key: str):
    if c.failures:
        return [key, c.method, "—", "—", "—", "—", "—", "—", f"not run: {c.failures[:60]}"]
    return [key, c.method, f"{c.median_iterations:.0f}", _fmt_ms(c.median_ms),
            _fmt_ms(c.p95_ms), _fmt_ms(c.cpu_median_ms), _fmt_ms(c.cpu_p95_ms),
            f"{c.success:.0f}",
            f"{100 * np.mean(c.inside):.0f}"]


def verdicts(study: Study) -> list[str]:
    """Each of the paper's claims against the numbers, in one sentence each (generated)."""
    out = []
    cells = [c for c in study.dof_cells + study.precision_cells if c.times]
    # claim 1: all three interactive at 1e-2 .. 1e-4
    lines = []
    for m in PAPER_METHODS:
        cs = [c for c in cells if c.method == m and c.distance != "out" and c.tolerance >= 1e-4]
        if not cs:
            continue
        worst_p95 = max(c.cpu_p95_ms for c in cs)
        worst_wall = max(c.p95_ms for c in cs)
        worst_ok = min(c.success for c in cs)
        ok = worst_p95 <= 1e3 * INTERACTIVE_S
        lines.append(f"`{m}`: worst p95 {_fmt_ms(worst_p95)} ms CPU ({_fmt_ms(worst_wall)} ms "
                     f"wall), lowest success {worst_ok:.0f} % "
                     f"→ {'interactive' if ok else 'not interactive'} by the 33 ms test")
    out.append("**Claim 1: all three methods are interactive at precision 0.01 to 0.0001.** "
               + "; ".join(lines) + ".")
    # claim 2: speed depends on DOF, precision and distance
    parts = []
    for m in METHODS:
        far = sorted((c for c in study.dof_cells if c.method == m and c.distance == "far"
                      and c.times), key=lambda c: c.dof)
        prec = sorted((c for c in study.precision_cells if c.method == m and c.times),
                      key=lambda c: -c.tolerance)
        dist = {c.distance: c for c in study.dof_cells if c.method == m and c.times
                and c.chain == DISTANCE_CHAIN}
        if len(far) < 2 or len(prec) < 2:
            continue
        s = (f"`{m}`: {far[0].dof}→{far[-1].dof} DOF {_fmt_ms(far[0].cpu_median_ms)}→"
             f"{_fmt_ms(far[-1].cpu_median_ms)} ms; tolerance {prec[0].tolerance:g}→"
             f"{prec[-1].tolerance:g} {_fmt_ms(prec[0].cpu_median_ms)}→"
             f"{_fmt_ms(prec[-1].cpu_median_ms)} ms")
        if all(d in dist for d in DISTANCES):
            s += (f"; near/far/out {_fmt_ms(dist['near'].cpu_median_ms)}/"
                  f"{_fmt_ms(dist['far'].cpu_median_ms)}/{_fmt_ms(dist['out'].cpu_median_ms)} ms")
        parts.append(s)
    out.append("**Claim 2: speed depends on the DOF, the precision and the target distance.** "
               "Median CPU time per solve: "
               + "; ".join(parts) + ".")
    # claim 3: per-pass behaviour
    if study.passes:
        firsts = {m: med[1] for m, (ks, med) in study.passes.items() if len(med) > 1}
        start_error = next(iter(study.passes.values()))[1][0]
        ranked = ", ".join(f"`{m}` {e * 100:.1f} cm" for m, e in
                           sorted(firsts.items(), key=lambda kv: kv[1]))
        out.append("**Claim 3: the simple and CCD methods change the pose at once, the Jacobian "
                   "method after a pass over the whole chain.** Median error after one pass "
                   f"({study.passes_chain}, far targets, {100 * start_error:.1f} cm at the "
                   f"start): {ranked}.")
    return out


COMMENTARY_MARK = "<!-- commentary: kept when the study is re-run -->"


def write_report(study: Study, files: dict[str, Path], path: Path) -> str:
    old = path.read_text() if path.exists() else ""
    commentary = ""
    if COMMENTARY_MARK in old:
        commentary = old.split(COMMENTARY_MARK, 1)[1].split(COMMENTARY_MARK, 1)[0].strip("\n")
    rel = {k: Path(v).relative_to(path.parent).as_posix() for k, v in files.items()}
    heads = ["chain (DOF)", "method", "iterations (median)", "median ms", "p95 ms",
             "CPU median ms", "CPU p95 ms", "success %", "inside limits %"]
    lines = [
        "# The paper's IK study, reproduced",
        "",
        "Generated by `manikin study ik` (`python benchmarks/ik_study.py`)"
        + (" **with `--quick`: a tiny grid, not the study**" if study.quick else "")
        + f"; {study.n} seeded targets per cell, {study.seconds:.0f} s in all. Machine: "
        + summary(("manikin", "numpy", "numba", "matplotlib")) + " at the end" + ".",
        "",
        "Filkorn and Kocan claim that their three IK methods (the simple vector method, the "
        "Jacobian transpose and CCD) are interactive at a precision of 0.01 to 0.0001, that "
        "their speed depends on the number of DOF, the precision and the target distance, and "
        "that the simple and CCD methods change the pose at once while the Jacobian method "
        "changes it after a pass over the whole chain. We ran each method of `manikin.solve_ik` "
        "(and the two modern ones, `dls` and `fabrik`) on chains of the LOA2 humanoid.",
        "",
        "Set-up: each chain is cut out of `manikin.models.humanoid()` and anchored at its base "
        "joint's parent; it starts from the rest pose with every angle moved a fifth of the way "
        "to the middle of its range (elbow flexed 15°, off the straight-arm singularity); the "
        "effector is the "
        "knuckle of the middle finger (the fingertip for the longest chain). Targets: *near* = "
        "FK of the start pose moved by about 0.1 rad per joint axis, *far* = FK of a random "
        "pose inside the joint limits, *out* = 1.25 × the chain's reach from its base. "
        "Success is judged here by FK of the returned pose, with every joint inside its limits; "
        "out of reach it means ending within 1 mm of the best error any method reached. "
        "*Interactive* is taken as p95 ≤ 33 ms of CPU time per solve (one frame at 30 Hz), "
        "over the reachable (near and far) targets at tolerances 1e-2 to 1e-4. Times are per "
        "solve on one core, solver defaults except the tolerance; wall-clock medians and p95 "
        "are given too, but the machine is shared (2 cores, other jobs running), so wall p95 "
        "includes time slices taken by other processes; CPU time (`time.thread_time`) does "
        "not.",
        "",
        "## Verdicts (generated from the numbers below)",
        "",
    ]
    lines += [f"- {v}" for v in verdicts(study)]
    lines += ["", COMMENTARY_MARK, commentary or "(no commentary yet)", COMMENTARY_MARK, ""]
    lines += ["## Chain DOF and target distance (tolerance 1e-4 m)", "",
              f"![IK vs DOF]({rel['dof']})", ""]
    chains = ", ".join(f"{c.label}: {c.dof} DOF, {c.joints} joints, reach {c.reach:.2f} m"
                       for c in study.chains)
    lines += [f"Chains: {chains}.", ""]
    for distance in DISTANCES:
        lines += [f"### {distance}", ""]
        rows = [_cell_row(c, f"{c.chain} ({c.dof})") for c in study.dof_cells
                if c.distance == distance]
        lines += [_table(heads, rows), ""]
        if distance == "out":
            rows = []
            for c in study.dof_cells:
                if c.distance == "out" and c.errors:
                    rows.append([f"{c.chain} ({c.dof})", c.method,
                                 f"{100 * np.median(c.errors):.1f}",
                                 f"{100 * np.max(c.errors):.1f}"])
            lines += ["Final distance to the unreachable target (cm):", "",
                      _table(["chain (DOF)", "method", "median", "max"], rows), ""]
    lines += [f"## Requested precision ({study.precision_chain}, far targets)", "",
              f"![IK vs precision]({rel['precision']})", ""]
    rows = [_cell_row(c, f"{c.tolerance:g}") for c in study.precision_cells]
    lines += [_table(["tolerance (m)"] + heads[1:], rows), ""]
    lines += [f"## Error pass by pass ({study.passes_chain}, far targets)", "",
              f"![error per pass]({rel['passes']})", "",
              "Each point is a solve with `max_iterations = k`, no nudges and no restarts "
              "(tolerance 1e-9): the median "
              "effector error after k iterations. One iteration of `vector` and `ccd` turns the "
              "joints one after another, each seeing the effector already moved by the joints "
              "before it; one iteration of `jacobian_transpose` (and `dls`) computes every "
              "joint's step from the same Jacobian and applies them together.", ""]
    if study.passes:
        ks = max((v[0] for v in study.passes.values()), key=len)
        rows = []
        for m, (kk, med) in study.passes.items():
            rows.append([m] + [f"{100 * e:.3g}" for e in med] + [""] * (len(ks) - len(kk)))
        lines += [_table(["method \\ k (cm)"] + [str(k) if k else "start" for k in ks], rows),
                  ""]
    text = "\n".join(lines)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return text


def study_ik(out: Path, quick: bool, n: int | None = None, verbose: bool = True) -> Path:
    """Run the study, write ``<out>/ik-study.md`` and ``<out>/img/ik-study-*.png``."""
    n = n if n is not None else (2 if quick else 30)
    log = (lambda *a: print(*a, file=sys.stderr, flush=True)) if verbose else None
    study = run_study(n=n, quick=quick, log=log)
    files = plot_study(study, out / "img")
    path = out / "ik-study.md"
    write_report(study, files, path)
    return path


# ---- the command ------------------------------------------------------------------------------
def add_parser(subparsers) -> None:
    p = subparsers.add_parser("study", help="reproduce the paper's studies (ik)",
                              description="Reproduce the paper's studies and write the report.")
    p.add_argument("what", choices=["ik"], help="which study: ik (the IK methods)")
    p.add_argument("--out", type=Path, default=Path("docs"),
                   help="directory for ik-study.md and img/ (default: docs)")
    p.add_argument("--quick", action="store_true", help="a tiny grid, to check the pipeline")
    p.add_argument("--targets", type=int, default=None,
                   help="targets per cell (default 30, 2 with --quick)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=_run)


def _run(args) -> int:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("manikin study: error: the plots need matplotlib: pip install 'manikin[plot]'",
              file=sys.stderr)
        return 1
    if args.targets is not None and args.targets < 1:
        print("manikin study: error: --targets must be at least 1", file=sys.stderr)
        return 2
    if args.out.exists() and not args.out.is_dir():
        print(f"manikin study: error: --out {args.out}: is a file, not a folder",
              file=sys.stderr)
        return 1
    path = study_ik(args.out, args.quick, args.targets, verbose=not args.quiet)
    print(path)
    return 0
