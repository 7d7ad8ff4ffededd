"""Inverse-kinematics benchmark: manikin's solvers vs ikpy vs a DLS loop on pinocchio, in one run.

Run: ``make bench`` (through ``benchmarks/run_all.py``) or ``python benchmarks/ik.py [--quick]
[--write]``. One core (NUMBA_NUM_THREADS=1 before numba loads). Prints Markdown tables;
``--write`` replaces the "Inverse kinematics" section of docs/benchmarks.md.

Problems (identical for every solver):

- chains loaded from URDF (``tests/data/urdf/human_arm_7dof.urdf``, 7 DOF, and
  ``human_spine_arm_17dof.urdf``, 17 DOF): manikin through ``manikin.load_urdf``, pinocchio
  through ``pin.buildModelFromUrdf``, ikpy through ``Chain.from_urdf_file``;
- 200 seeded targets for the effector ``hand_tip``: FK of configurations drawn uniformly inside
  the joint limits, so every target is reachable;
- every solver starts from the same configuration ``START`` (elbow bent 30 degrees, the rest
  at zero or the nearest limit);
- success is judged here, by manikin's FK of the returned configuration (the tests show it
  equals pinocchio's to 1e-15): position error < 1e-4 m (position only), or < 1e-5 m and
  < 1e-4 rad (full pose); a solution outside the joint limits (beyond 1e-9) is a failure.

Whole body: ``manikin.models.humanoid()`` (LOA2) with five effectors (both wrists, both ankles,
the skull base), targets moving along a smooth 200-frame drag path, each solve warm-started from
the previous frame's result.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from common import machine_markdown, table  # noqa: E402

import manikin  # noqa: E402
from manikin.io.urdf import configuration_names, joint_arrays, pose_from_configuration  # noqa: E402
from manikin.rotations.quaternion import quat_conjugate, quat_multiply  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "urdf"
CHAINS = {
    "arm 7 DOF": DATA / "human_arm_7dof.urdf",
    "pelvis-wrist 17 DOF": DATA / "human_spine_arm_17dof.urdf",
}
TIP = "hand_tip"
METHODS = ("dls", "vector", "jacobian_transpose", "ccd", "fabrik")
POS_TOL = 1e-4
FULL_POS_TOL, FULL_ROT_TOL = 1e-5, 1e-4


# ---- problems ---------------------------------------------------------------------------------
@dataclass
class Problem:
    name: str
    path: Path
    skeleton: manikin.Skeleton
    names: list[str]  # URDF joint names, manikin configuration order
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray
    configs: np.ndarray  # (N, n) the configurations the targets come from
    positions: np.ndarray  # (N, 3) target positions of TIP
    orientations: np.ndarray  # (N, 4) target wxyz orientations of TIP
    tip: int = field(default=-1)


def make_problem(name: str, path: Path, n: int, seed: int) -> Problem:
    sk = manikin.load_urdf(path)
    names = configuration_names(sk)
    moving = [i for i, k in enumerate(sk.kinds) if k == "hinge"]
    lower, upper = sk.lower[moving, 0].copy(), sk.upper[moving, 0].copy()
    rng = np.random.default_rng(seed)
    configs = rng.uniform(lower, upper, size=(n, len(names)))
    start = np.clip(np.zeros(len(names)), lower, upper)
    start[names.index("elbow_flexion")] = -math.radians(30)
    tip = sk.index(TIP)
    wr, wp = fk(sk, configs)
    return Problem(name, path, sk, names, lower, upper, start, configs, wp[:, tip], wr[:, tip],
                   tip)


def fk(sk, q):
    rot, trans = joint_arrays(sk, q)
    return manikin.forward_kinematics(sk, rot, np.zeros(3), trans)


def errors(problem: Problem, q: np.ndarray, k: int) -> tuple[float, float]:
    """Position (m) and orientation (rad) error of configuration ``q`` against target ``k``."""
    wr, wp = fk(problem.skeleton, q)
    dp = float(np.linalg.norm(wp[problem.tip] - problem.positions[k]))
    d = quat_multiply(quat_conjugate(problem.orientations[k]), wr[problem.tip])
    da = float(2 * math.atan2(np.linalg.norm(d[1:]), abs(d[0])))
    return dp, da


def in_limits(problem: Problem, q: np.ndarray) -> bool:
    return bool(np.all(q >= problem.lower - 1e-9) and np.all(q <= problem.upper + 1e-9))


@dataclass
class Row:
    solver: str
    chain: str
    mode: str
    times: list = field(default_factory=list)
    cpu: list = field(default_factory=list)  # thread CPU time: what other load cannot inflate
    ok: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    note: str = ""

    def cells(self):
        t = np.array(self.times) * 1e6
        it = np.array([i for i in self.iterations if i is not None])
        iters = f"{np.median(it):.0f} / {np.mean(it):.1f}" if it.size else "n/a"
        c = np.array(self.cpu) * 1e6
        return [self.solver, self.chain, self.mode, f"{np.median(t):.1f}",
                f"{np.percentile(t, 95):.1f}", f"{np.median(c):.0f} / {np.percentile(c, 95):.0f}",
                f"{100 * np.mean(self.ok):.1f}", iters,
                len(self.times), self.note]


HEADERS = ["solver", "chain", "target", "median µs", "p95 µs", "CPU median / p95 µs", "success %",
           "iterations median / mean", "targets", "notes"]


def judge(problem, q, k, full) -> bool:
    dp, da = errors(problem, q, k)
    if not in_limits(problem, q):
        return False
    if full:
        return dp < FULL_POS_TOL and da < FULL_ROT_TOL
    return dp < POS_TOL


# ---- manikin ----------------------------------------------------------------------------------
def manikin_available() -> bool:
    try:
        manikin.solve_ik  # noqa: B018
        manikin.Target  # noqa: B018
    except (AttributeError, ImportError):
        return False
    return True


MANIKIN_RESTARTS = 10  # as the pinocchio loop: random restarts when an attempt fails


def run_manikin(problem: Problem, method: str, full: bool, n: int) -> Row:
    from manikin.io.urdf import configuration_from_pose

    sk = problem.skeleton
    start = pose_from_configuration(sk, problem.start)
    tol = FULL_POS_TOL if full else POS_TOL
    row = Row(f"manikin {method}", problem.name, "pose" if full else "position",
              note=f"restarts={MANIKIN_RESTARTS}, defaults otherwise")

    def target(k):
        if full:
            return {TIP: manikin.Target(position=problem.positions[k],
                                        orientation=problem.orientations[k])}
        return {TIP: manikin.Target(position=problem.positions[k])}

    kw = {"restarts": MANIKIN_RESTARTS}
    if full:
        kw["orientation_tolerance"] = FULL_ROT_TOL
    manikin.solve_ik(sk, start, target(0), method=method, tolerance=tol, **kw)  # warm up
    for k in range(n):
        tg = target(k)
        t0, c0 = time.perf_counter(), time.thread_time()
        res = manikin.solve_ik(sk, start, tg, method=method, tolerance=tol, **kw)
        row.times.append(time.perf_counter() - t0)
        row.cpu.append(time.thread_time() - c0)
        q = configuration_from_pose(sk, res.pose)
        row.ok.append(judge(problem, q, k, full))
        row.iterations.append(int(res.iterations))
    return row


OVERHEAD_BATCH = 20  # calls per timed batch of the overhead row


def run_overhead(problem: Problem, n: int) -> Row:
    """``solve_ik`` on a target the start pose already reaches: 0 iterations, so the time is
    the per-call cost around the solver kernel (checks, chain lookup, result). Timed in ``n``
    batches of ``OVERHEAD_BATCH`` calls (each reading ``converged``), the time per call of each
    batch: one read of the thread's CPU clock costs ~1.5 µs here, too much next to the call."""
    sk = problem.skeleton
    start = pose_from_configuration(sk, problem.start)
    wr, wp = fk(sk, problem.start)
    tg = {TIP: manikin.Target(position=wp[problem.tip])}
    row = Row("manikin dls, target already reached", problem.name, "position",
              note=f"per-call overhead (0 iterations), batches of {OVERHEAD_BATCH} calls")
    manikin.solve_ik(sk, start, tg)
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.thread_time()
        for _ in range(OVERHEAD_BATCH):
            res = manikin.solve_ik(sk, start, tg)
            ok = res.converged
        row.times.append((time.perf_counter() - t0) / OVERHEAD_BATCH)
        row.cpu.append((time.thread_time() - c0) / OVERHEAD_BATCH)
        row.ok.append(bool(ok))
        row.iterations.append(int(res.iterations))
    return row


# ---- pinocchio: the DLS loop of pinocchio's documentation, with limits and restarts -----------
def run_pinocchio(problem: Problem, full: bool, n: int, restarts: int = 10,
                  iterations: int = 100) -> Row:
    """pinocchio's "inverse kinematics" example (frame Jacobian, a damped least-squares
    step, ``pin.integrate``; computeJointJacobians + getFrameJacobian, which also runs the FK),
    with the step clipped to the joint limits and up to ``restarts`` random restarts (seeded)
    of ``iterations`` iterations each. Full step (DT = 1) and damping 1e-6: faster than the
    example's DT = 0.1 here at the same success."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(problem.path))
    data = model.createData()
    fid = model.getFrameId(TIP)
    # manikin order -> pinocchio q index
    idx = np.array([model.joints[model.getJointId(nm)].idx_q for nm in problem.names])
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    rng = np.random.default_rng(7)
    dt, damp = 1.0, 1e-6
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    local = pin.ReferenceFrame.LOCAL
    eye3, eye6 = np.eye(3), np.eye(6)
    row = Row("pinocchio DLS", problem.name, "pose" if full else "position",
              note=f"{restarts} restarts x {iterations} it")

    def solve(q, target_p, target_m):
        total = 0
        oMdes = pin.SE3(target_m, target_p)
        for attempt in range(restarts + 1):
            if attempt:
                q = rng.uniform(lo, hi)
            for _ in range(iterations):
                total += 1
                pin.computeJointJacobians(model, data, q)  # FK + joint Jacobians, one pass
                oMf = pin.updateFramePlacement(model, data, fid)
                J = pin.getFrameJacobian(model, data, fid, local if full else world)
                if full:
                    iMd = oMf.actInv(oMdes)
                    err = pin.log(iMd).vector
                    if (np.linalg.norm(iMd.translation) < FULL_POS_TOL
                            and np.linalg.norm(err[3:]) < FULL_ROT_TOL):
                        return q, total
                    J = -pin.Jlog6(iMd.inverse()) @ J
                    v = -J.T @ np.linalg.solve(J @ J.T + damp * eye6, err)
                else:
                    err = oMf.translation - target_p
                    if np.linalg.norm(err) < POS_TOL:
                        return q, total
                    J = J[:3]
                    v = -J.T @ np.linalg.solve(J @ J.T + damp * eye3, err)
                q = np.clip(pin.integrate(model, q, v * dt), lo, hi)
        return q, total

    from manikin.rotations.matrix import matrix_from_quat

    q0 = np.zeros(model.nq)
    q0[idx] = problem.start
    mats = matrix_from_quat(problem.orientations)
    solve(q0.copy(), problem.positions[0], mats[0])
    for k in range(n):
        t0, c0 = time.perf_counter(), time.thread_time()
        q, its = solve(q0.copy(), problem.positions[k], mats[k])
        row.times.append(time.perf_counter() - t0)
        row.cpu.append(time.thread_time() - c0)
        row.ok.append(judge(problem, q[idx], k, full))
        row.iterations.append(its)
    return row


# ---- ikpy -------------------------------------------------------------------------------------
def run_ikpy(problem: Problem, full: bool, n: int) -> Row:
    """``Chain.from_urdf_file(...).inverse_kinematics(target, initial_position=START)``, ikpy's
    default optimiser (scipy least squares within the bounds)."""
    import ikpy.chain

    root = problem.skeleton.root
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ikpy.chain.Chain.from_urdf_file(str(problem.path), base_elements=[root])
    link_names = [link.name for link in chain.links]
    mask = [nm in problem.names for nm in link_names]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ikpy.chain.Chain.from_urdf_file(str(problem.path), base_elements=[root],
                                                active_links_mask=mask)
    pos = [link_names.index(nm) for nm in problem.names]
    init = np.zeros(len(link_names))
    init[pos] = problem.start
    from manikin.rotations.matrix import matrix_from_quat

    mats = matrix_from_quat(problem.orientations)
    row = Row("ikpy", problem.name, "pose" if full else "position", note="default optimiser")
    for k in range(n):
        kw = {"target_orientation": mats[k], "orientation_mode": "all"} if full else {}
        t0, c0 = time.perf_counter(), time.thread_time()
        sol = chain.inverse_kinematics(problem.positions[k], initial_position=init, **kw)
        row.times.append(time.perf_counter() - t0)
        row.cpu.append(time.thread_time() - c0)
        row.ok.append(judge(problem, np.asarray(sol)[pos], k, full))
        row.iterations.append(None)
    return row


# ---- whole body -------------------------------------------------------------------------------
# H-Anim 2.0 names first, then the H-Anim 1.1 aliases
WHOLE_BODY_EFFECTORS = (("l_radiocarpal", "l_wrist"), ("r_radiocarpal", "r_wrist"),
                        ("l_talocrural", "l_ankle"), ("r_talocrural", "r_ankle"),
                        ("skullbase",))


def drag_path(sk, frames: int, seed: int) -> np.ndarray:
    """Local rotations ``(frames, J, 4)``: the rest pose moving smoothly through three random
    poses of the upper body (spine, arms, neck, fingers inside their limits; legs at rest), so
    the effector targets along it are reachable and move a few millimetres per frame. Per-axis
    (Euler) joints are interpolated in their angles, whose box is convex, so every frame is
    inside the limits; cone joints through their rotation vector, then projected."""
    from manikin.constraints import (
        MODE_EULER,
        coordinates_from_rotations,
        joint_modes,
        project_rotations,
        random_rotations,
        rotations_from_coordinates,
    )

    upper = np.zeros(len(sk), bool)
    top = sk.index("vl5") if "vl5" in sk else 0
    for j in range(len(sk)):
        k = j
        while k >= 0 and k != top:
            k = int(sk.parents[k])
        upper[j] = k == top
    rng = np.random.default_rng(seed)
    keys = coordinates_from_rotations(sk, np.repeat(sk.rest_rotations[None], 4, axis=0))
    rnd = coordinates_from_rotations(sk, random_rotations(sk, 3, seed=rng))
    modes, _ = joint_modes(sk)
    for j in np.flatnonzero(upper):
        n = int(sk.n_axes[j])
        if modes[j] == MODE_EULER:
            lo = np.clip(sk.lower[j, :n], -np.pi, np.pi)
            hi = np.clip(sk.upper[j, :n], -np.pi, np.pi)
            keys[1:, j, :n] = rng.uniform(lo, hi, size=(3, n))
        else:
            keys[1:, j] = rnd[:, j]
    s = np.linspace(0, 3, frames)
    i = np.minimum(s.astype(int), 2)
    w = (s - i)[:, None, None]
    w = 0.5 - 0.5 * np.cos(np.pi * w)  # ease in and out at each key pose
    coords = (1 - w) * keys[i] + w * keys[i + 1]
    return project_rotations(sk, rotations_from_coordinates(sk, coords))[0]


def run_whole_body(frames: int, method: str = "dls") -> Row | None:
    try:
        from manikin import models
        sk = models.humanoid()
    except (ImportError, AttributeError) as exc:
        print(f"(whole body skipped: {exc})", file=sys.stderr)
        return None
    effectors = [next((n for n in names if n in sk), None) for names in WHOLE_BODY_EFFECTORS]
    if None in effectors:
        print(f"(whole body skipped: effectors {WHOLE_BODY_EFFECTORS} not all in the model)",
              file=sys.stderr)
        return None
    path = drag_path(sk, frames, seed=11)
    _, wp = manikin.forward_kinematics(sk, path, sk.offsets[0])
    idx = sk.indices(effectors)
    row = Row(f"manikin {method}", f"{sk.name or 'humanoid'} whole body", "5 effectors",
              note=f"{frames}-frame drag, warm start")
    current = sk.rest_pose()

    def targets(f):
        return {e: manikin.Target(position=wp[f, i]) for e, i in zip(effectors, idx, strict=True)}

    manikin.solve_ik(sk, current, targets(1), method=method, tolerance=POS_TOL)
    for f in range(frames):
        tg = targets(f)
        t0, c0 = time.perf_counter(), time.thread_time()
        res = manikin.solve_ik(sk, current, tg, method=method, tolerance=POS_TOL)
        row.times.append(time.perf_counter() - t0)
        row.cpu.append(time.thread_time() - c0)
        row.iterations.append(int(res.iterations))
        _, got = manikin.forward_kinematics(sk, res.pose.rotations, res.pose.root_position,
                                            res.pose.translations)
        err = max(np.linalg.norm(got[sk.index(e)] - tg[e].position) for e in effectors)
        row.ok.append(err < POS_TOL)
        current = res.pose
    return row


# ---- main -------------------------------------------------------------------------------------
TARGETS_TEXT = """Targets (issue 3): position only at 1e-4 m, `dls` median ≤ 20 µs, p95 ≤ 200 µs,
success ≥ 99.5 %; `vector`, `jacobian_transpose`, `ccd` ≥ 95 % success; full pose (1e-5 m,
1e-4 rad) with `dls` ≥ 99.5 % success and median ≤ 100 µs; whole body (5 effectors, warm start)
median ≤ 1 ms. Issue 12: `dls` median CPU time ≤ 0.12× pinocchio's DLS in the same run, and
≤ 4 µs per call for a target already reached."""


class _Rows(list):
    def append(self, row):  # progress on stderr, one line per finished row
        print(" | ".join(str(c) for c in row.cells()), file=sys.stderr, flush=True)
        super().append(row)


def run(n: int, n_ikpy: int, frames: int, peers: bool = True) -> list[Row]:
    rows: list[Row] = _Rows()
    have_manikin = manikin_available()
    for name, path in CHAINS.items():
        problem = make_problem(name, path, n, seed=2024)
        for full in (False, True):
            if have_manikin:
                if not full:
                    rows.append(run_overhead(problem, n))
                for method in METHODS if not full else ("dls",):
                    try:
                        rows.append(run_manikin(problem, method, full, n))
                    except Exception as exc:  # a solver that is not there yet
                        print(f"(manikin {method} skipped: {type(exc).__name__}: {exc})",
                              file=sys.stderr)
            if peers:
                try:
                    rows.append(run_pinocchio(problem, full, n))
                except ImportError:
                    print("(pinocchio not installed: pip install -e .[bench])", file=sys.stderr)
                try:  # ikpy's full pose takes 0.1-0.3 s a solve: a quarter of the targets
                    rows.append(run_ikpy(problem, full, min(n, n_ikpy // 4 if full else n_ikpy)))
                except ImportError:
                    print("(ikpy not installed: pip install -e .[bench])", file=sys.stderr)
    if have_manikin:
        row = run_whole_body(frames)
        if row is not None:
            rows.append(row)
    return rows


def target_checks(rows: list[Row]) -> list[list]:
    """The issue's targets against the measured rows: (target, chain, measured, met?)."""
    out = []

    def find(solver, mode):
        return [r for r in rows if r.solver == solver and r.mode == mode and r.times]

    def add(what, r, value, ok):
        out.append([what, r.chain, value, "yes" if ok else "**no**"])

    for r in find("manikin dls", "position"):
        t = np.array(r.times) * 1e6
        add("dls median ≤ 20 µs", r, f"{np.median(t):.1f} µs", np.median(t) <= 20)
        add("dls p95 ≤ 200 µs", r, f"{np.percentile(t, 95):.1f} µs",
            np.percentile(t, 95) <= 200)
        add("dls success ≥ 99.5 %", r, f"{100 * np.mean(r.ok):.1f} %", np.mean(r.ok) >= 0.995)
    for m in ("vector", "jacobian_transpose", "ccd"):
        for r in find(f"manikin {m}", "position"):
            add(f"{m} success ≥ 95 %", r, f"{100 * np.mean(r.ok):.1f} %", np.mean(r.ok) >= 0.95)
    for r in find("manikin dls", "pose"):
        t = np.array(r.times) * 1e6
        add("full pose dls success ≥ 99.5 %", r, f"{100 * np.mean(r.ok):.1f} %",
            np.mean(r.ok) >= 0.995)
        add("full pose dls median ≤ 100 µs", r, f"{np.median(t):.1f} µs", np.median(t) <= 100)
    for mode in ("position", "pose"):
        for r in find("manikin dls", mode):
            pin = [p for p in find("pinocchio DLS", mode) if p.chain == r.chain]
            if pin:
                k = np.median(r.cpu) / np.median(pin[0].cpu)
                add(f"dls ({mode}) CPU median ≤ 0.12× pinocchio DLS", r, f"{k:.3f}×", k <= 0.12)
    for r in find("manikin dls, target already reached", "position"):
        c = np.median(r.cpu) * 1e6
        add("already reached: CPU median ≤ 4 µs", r, f"{c:.1f} µs", c <= 4)
    for r in find("manikin dls", "5 effectors"):
        t = np.array(r.times) * 1e6
        add("whole body median ≤ 1 ms", r, f"{np.median(t):.1f} µs", np.median(t) <= 1000)
    return out


def markdown(rows: list[Row], n: int) -> str:
    return "\n".join([
        "## Inverse kinematics",
        "",
        "`python benchmarks/ik.py --write` (part of `make bench`). Chains from URDF "
        "(`tests/data/urdf/human_arm_7dof.urdf`, `human_spine_arm_17dof.urdf`) loaded by each "
        f"library; {n} seeded reachable targets (FK of random configurations inside the limits); "
        "every solver starts from the same pose; success judged by the same FK check, inside "
        "the limits. Time per solve on one core: wall clock around the call (median, p95), and "
        "the thread's CPU time (`time.thread_time`, 1 µs resolution on Linux), which time "
        "slices taken by other processes on this shared 2-core machine cannot inflate.",
        "",
        TARGETS_TEXT,
        "",
        table(HEADERS, [r.cells() for r in rows]),
        "",
        "Against the targets:",
        "",
        table(["target", "chain", "measured", "met"], target_checks(rows)),
        "",
        machine_markdown(),
        f"- load average at the end of the run: {os.getloadavg()[0]:.1f} (shared machine: wall "
        "p95 includes other processes' time slices; CPU time does not)",
    ])


def main(argv=None, *, write: bool | None = None) -> int:
    """Command line entry; ``benchmarks/run_all.py`` calls ``main(write=...)``."""
    if write is not None and argv is None:
        argv = []  # called from run_all: its own arguments are not ours
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="20 targets, ikpy on 5")
    ap.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    ap.add_argument("--no-peers", action="store_true", help="manikin only")
    args = ap.parse_args(argv)
    if write is not None:
        args.write = write
    n, n_ikpy, frames = (20, 5, 20) if args.quick else (200, 200, 200)
    rows = run(n, n_ikpy, frames, peers=not args.no_peers)
    text = markdown(rows, n)
    print(text)
    if args.write:
        from update_docs import replace_section

        replace_section("Inverse kinematics", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
