"""MuJoCo as a forward-kinematics peer: manikin vs ``mujoco.mj_kinematics`` vs pinocchio on the
same MJCF humanoids, per call and batched, in one run.

Run: ``python benchmarks/mujoco_fk.py [--write]`` (``make bench`` runs it through run_all.py). One
core: ``NUMBA_NUM_THREADS=1``; MuJoCo's ``Batch`` gets ``nthread=1``. Every peer is checked
against MuJoCo's body positions to 1e-9 before it is timed.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import sys  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from common import publish, publish_with_machine, table, time_call  # noqa: E402

import manikin  # noqa: E402
from manikin.constraints import random_rotations  # noqa: E402
from manikin.io.mjcf import format_mjcf, load_mjcf, pose_from_qpos, qpos_from_motion  # noqa: E402

try:
    import mujoco
    import mujoco.batch
except ImportError:  # the bench extra is optional
    mujoco = None
try:
    import pinocchio as pin
except ImportError:
    pin = None

ROOT = Path(__file__).resolve().parents[1]
CMU = ROOT / "tests" / "data" / "mjcf" / "cmu_style_humanoid.xml"
Z_UP = np.array([0.5, 0.5, 0.5, 0.5])


class Case:
    """One figure in manikin and in MuJoCo, with N random poses in both forms."""

    def __init__(self, label: str, sk, model, up, rotations, roots, qpos, xml_path=None):
        self.label, self.sk, self.model, self.up = label, sk, model, up
        self.rotations, self.roots, self.qpos = rotations, roots, qpos
        self.data = mujoco.MjData(model)
        self.xml_path = xml_path
        self.pin = None
        self.check()

    def mujoco_positions(self, k: int) -> np.ndarray:
        self.data.qpos[:] = self.qpos[k]
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.xpos[1:].copy()

    def check(self) -> None:
        from manikin.rotations.quaternion import quat_apply

        idx = [self.sk.index(self.model.body(b).name) for b in range(1, self.model.nbody)]
        _, wp = manikin.forward_kinematics(self.sk, self.rotations[:8], self.roots[:8])
        for k in range(8):
            err = np.abs(quat_apply(self.up, wp[k, idx]) - self.mujoco_positions(k)).max()
            assert err < 1e-9, (self.label, k, err)


def cmu_case(n: int) -> Case:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sk = load_mjcf(CMU)
    model = mujoco.MjModel.from_xml_path(str(CMU))
    rng = np.random.default_rng(0)
    qpos = np.tile(model.qpos0, (n, 1))
    qpos[:, :3] += rng.normal(scale=0.3, size=(n, 3))
    quat = rng.normal(size=(n, 4))
    qpos[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    lo, hi = model.jnt_range[1:, 0], model.jnt_range[1:, 1]
    qpos[:, 7:] = rng.uniform(lo, hi, size=(n, len(lo)))
    pose = pose_from_qpos(sk, qpos)  # no joint anchors off the body origin: rotations suffice
    case = Case("CMU-style humanoid (tests/data/mjcf): 31 bodies, free root + 56 hinges, nq 63",
                sk, model, np.array([1.0, 0, 0, 0]), pose.rotations, pose.root_position, qpos)
    if pin is not None:
        pmodel = pin.buildModelFromMJCF(str(CMU))
        pdata = pmodel.createData()
        m0inv = pmodel.jointPlacements[1].inverse()
        qs = np.empty((n, pmodel.nq))
        for k in range(n):
            q = qpos[k]
            world = pin.SE3(pin.Quaternion(*q[3:7]).toRotationMatrix(), q[:3].copy())
            rel = m0inv * world  # pinocchio's free flyer moves relative to the body's placement
            qs[k] = np.concatenate([rel.translation, pin.Quaternion(rel.rotation).coeffs(),
                                    q[7:]])
        frames = [pmodel.getFrameId(model.body(b).name, pin.FrameType.BODY)
                  for b in range(1, model.nbody)]
        for k in range(8):
            pin.framesForwardKinematics(pmodel, pdata, qs[k])
            got = np.array([pdata.oMf[f].translation for f in frames])
            assert np.abs(got - case.mujoco_positions(k)).max() < 1e-9
        case.pin = (pmodel, pdata, qs)
    return case


def hanim_case(n: int) -> Case:
    sk = manikin.models.humanoid()
    model = mujoco.MjModel.from_xml_string(format_mjcf(sk))
    rot = random_rotations(sk, n, seed=1)
    roots = sk.offsets[0] + np.random.default_rng(1).normal(scale=0.3, size=(n, 3))
    qpos = qpos_from_motion(sk, rot, roots)
    return Case(f"H-Anim humanoid LOA2 exported by save_mjcf: {model.nbody - 1} bodies, "
                f"{model.njnt} joints, nq {model.nq}", sk, model, Z_UP, rot, roots, qpos)


def bench_latency(case: Case) -> list:
    r1, p1 = case.rotations[0].copy(), case.roots[0].copy()
    t_m = time_call(lambda: manikin.forward_kinematics(case.sk, r1, p1), repeats=7)
    q = case.qpos[0].copy()
    m, d = case.model, case.data

    def run_mj():
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)

    t_mj = time_call(run_mj, repeats=7)
    row = [case.label, f"{t_m * 1e6:.2f}", f"{t_mj * 1e6:.2f}", f"{t_mj / t_m:.2f}x"]
    if case.pin is not None:
        pmodel, pdata, qs = case.pin
        q0 = qs[0].copy()
        t_pin = time_call(lambda: pin.framesForwardKinematics(pmodel, pdata, q0), repeats=7)
        row += [f"{t_pin * 1e6:.2f}", f"{t_pin / t_m:.2f}x"]
    else:
        row += ["", ""]
    return row


def bench_batched(case: Case, sizes) -> list:
    rows = []
    m = case.model
    for n in sizes:
        rot, root = case.rotations[:n], case.roots[:n]
        out = manikin.forward_kinematics(case.sk, rot, root)
        buffers = (np.empty_like(out[0]), np.empty_like(out[1]))
        t_m = time_call(lambda rot=rot, root=root, b=buffers: manikin.forward_kinematics(
            case.sk, rot, root, out=b))
        k = min(n, 2_000)
        qk = case.qpos[:k]
        d = case.data

        def loop(qk=qk, d=d):
            for q in qk:
                d.qpos[:] = q
                mujoco.mj_kinematics(m, d)

        t_loop = time_call(loop, repeats=3) / k
        batch = mujoco.batch.Batch(m, nsim=n, nthread=1)
        xpos = batch.bind("xpos")  # derived fields are refreshed for bindings made before a call
        batch.qpos[:] = case.qpos[:n]
        stage = mujoco.mjtStage.mjSTAGE_POS
        batch.forward(stage=stage)
        for i in range(min(n, 4)):
            assert np.abs(xpos[i, 1:] - case.mujoco_positions(i)).max() < 1e-9
        t_batch = time_call(lambda b=batch, s=stage: b.forward(stage=s), repeats=3) / n
        row = [f"{n:,}", f"{n / t_m / 1e6:.2f}", f"{1 / t_loop / 1e6:.3f}",
               f"{1 / t_batch / 1e6:.3f}", f"{(n / t_m) * t_loop:.0f}x"]
        if case.pin is not None:
            pmodel, pdata, qs = case.pin
            qp = qs[:k]

            def run_pin(qp=qp, pmodel=pmodel, pdata=pdata):
                for q in qp:
                    pin.framesForwardKinematics(pmodel, pdata, q)

            t_pin = time_call(run_pin, repeats=3) / k
            row.append(f"{1 / t_pin / 1e6:.3f}")
        else:
            row.append("")
        rows.append(row)
    return rows


def main(write: bool = False) -> str:
    if mujoco is None:
        text = "## MuJoCo\n\n(mujoco is not installed: `pip install manikin[bench]`)\n"
        return publish("MuJoCo", text, write)
    sizes = (1, 100, 10_000)
    cases = [cmu_case(max(sizes)), hanim_case(max(sizes))]
    latency = [bench_latency(c) for c in cases]
    batched = {c.label: bench_batched(c, sizes) for c in cases}
    md = [
        "## MuJoCo",
        "",
        "`python benchmarks/mujoco_fk.py` — MuJoCo " + mujoco.__version__ + " as a forward-",
        "kinematics peer on the same MJCF models; one core (`NUMBA_NUM_THREADS=1`, MuJoCo",
        "`Batch(nthread=1)`), float64. Every peer's body positions are checked against",
        "`mj_kinematics` to 1e-9 before timing. Inputs differ by design: manikin takes local",
        "rotations `(N, J, 4)` and root positions (what `load_mjcf` + `pose_from_qpos` give),",
        "MuJoCo and pinocchio take `qpos`; converting qpos to rotations is not timed.",
        "",
        "### Per-call latency, one pose (µs)",
        "",
        "manikin: `forward_kinematics(skeleton, rotations (J, 4), root (3,))` from Python;",
        "MuJoCo: `d.qpos[:] = q; mj_kinematics(m, d)` (all bodies, geoms and sites);",
        "pinocchio: `framesForwardKinematics(model, data, q)` on `buildModelFromMJCF` of the",
        "same file (joints and body frames).",
        "",
        table(["model", "manikin", "mj_kinematics", "MuJoCo / manikin", "pinocchio",
               "pinocchio / manikin"], latency),
        "",
    ]
    for label, rows in batched.items():
        md += [
            f"### Batched throughput, {label} (million poses per second)",
            "",
            "manikin: one `forward_kinematics` call over the batch (`out=` buffers);",
            "mj_kinematics loop: a Python loop of `mj_kinematics` (up to 2,000 poses timed);",
            "MuJoCo Batch: `mujoco.batch.Batch.forward(stage=mjSTAGE_POS)` over the batch — the",
            "whole position stage (kinematics, com, tendons, collisions, mass matrix), MuJoCo's",
            "only batched kinematics entry point (its `rollout` steps the physics); the ratio is",
            "manikin over the mj_kinematics loop.",
            "",
            table(["poses", "manikin", "mj_kinematics loop", "MuJoCo Batch (POS stage)",
                   "manikin / mj_kinematics", "pinocchio loop"], rows),
            "",
        ]
    return publish_with_machine("MuJoCo", md, write)


if __name__ == "__main__":
    main(write="--write" in sys.argv)
