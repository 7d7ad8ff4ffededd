"""Forward-kinematics benchmark: manikin vs plain numpy vs pinocchio, in one run.

Run: ``make bench`` (or ``python benchmarks/fk.py``). One core: NUMBA_NUM_THREADS=1 is set
before numba loads. Prints Markdown; ``--write`` updates docs/benchmarks.md.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from common import machine_markdown, publish, table, time_call  # noqa: E402

import manikin  # noqa: E402
from manikin import Joint, Skeleton  # noqa: E402
from manikin.rotations import matrix_from_quat, quat_apply, quat_multiply  # noqa: E402

try:
    import pinocchio as pin
except ImportError:  # the bench extra is optional
    pin = None


def tree_24() -> Skeleton:
    """A 24-joint humanoid tree (the shape of a typical BVH capture skeleton)."""
    rng = np.random.default_rng(24)
    spec = [("Hips", None)]
    spec += [("Spine", "Hips"), ("Spine1", "Spine"), ("Spine2", "Spine1"), ("Spine3", "Spine2"),
             ("Neck", "Spine3"), ("Head", "Neck"), ("Jaw", "Head")]
    for side in "LR":
        spec += [(f"{side}Shoulder", "Spine3"), (f"{side}Arm", f"{side}Shoulder"),
                 (f"{side}ForeArm", f"{side}Arm"), (f"{side}Hand", f"{side}ForeArm")]
        spec += [(f"{side}UpLeg", "Hips"), (f"{side}Leg", f"{side}UpLeg"),
                 (f"{side}Foot", f"{side}Leg"), (f"{side}Toe", f"{side}Foot")]
    joints = [Joint(n, p, tuple(rng.normal(scale=0.2, size=3)), "free" if p is None else "ball")
              for n, p in spec]
    return Skeleton(joints)


def chain(dofs: list[str], name: str) -> Skeleton:
    """A serial chain, one joint per entry: 'ball', 'hinge', 'universal'."""
    rng = np.random.default_rng(len(dofs))
    joints = [Joint(f"{name}0", None, (0, 0, 0), "fixed")]
    for k, kind in enumerate(dofs, 1):
        joints.append(Joint(f"{name}{k}", f"{name}{k - 1}", tuple(rng.normal(scale=0.2, size=3)),
                            kind))
    return Skeleton(joints)


ARM_7 = ["ball", "hinge", "hinge", "universal"]  # shoulder 3, elbow 1, forearm twist 1, wrist 2
CHAIN_17 = ["ball", "ball", "ball", "hinge"] + ARM_7  # 3 spine x 3, clavicle 1, arm 7


def random_rotations(rng, shape) -> np.ndarray:
    q = rng.normal(size=(*shape, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def numpy_fk_batched(sk: Skeleton, rotations, root):
    """Plain numpy: vectorised over the batch, a Python loop over joints."""
    wr = np.empty_like(rotations)
    wp = np.empty((*rotations.shape[:-1], 3))
    wr[:, 0] = rotations[:, 0]
    wp[:, 0] = root
    for j in range(1, len(sk.names)):
        p = sk.parents[j]
        wr[:, j] = quat_multiply(wr[:, p], rotations[:, j])
        wp[:, j] = wp[:, p] + quat_apply(wr[:, p], sk.offsets[j])
    return wr, wp


def numpy_fk_naive(sk: Skeleton, rotations, root):
    """Naive numpy: a Python loop over poses and joints with 4x4 matrices."""
    J = len(sk.names)
    out = np.empty((rotations.shape[0], J, 4, 4))
    mats = matrix_from_quat(rotations)
    for n in range(rotations.shape[0]):
        for j in range(J):
            local = np.eye(4)
            local[:3, :3] = mats[n, j]
            p = sk.parents[j]
            if p < 0:
                local[:3, 3] = root[n]
                out[n, j] = local
            else:
                local[:3, 3] = sk.offsets[j]
                out[n, j] = out[n, p] @ local
    return out


def pinocchio_model(sk: Skeleton):
    """The same tree in pinocchio: a free-flyer root and spherical joints."""
    model = pin.Model()
    ids = []
    for j, name in enumerate(sk.names):
        parent = 0 if sk.parents[j] < 0 else ids[sk.parents[j]]
        placement = pin.SE3(np.eye(3), np.zeros(3) if j == 0 else sk.offsets[j].copy())
        jm = pin.JointModelFreeFlyer() if j == 0 else pin.JointModelSpherical()
        ids.append(model.addJoint(parent, jm, placement, name))
    return model, model.createData()


def pinocchio_q(rotations, root):
    """Configurations (N, 7 + 4 (J - 1)): xyz + xyzw quaternions."""
    xyzw = rotations[..., [1, 2, 3, 0]]
    return np.concatenate([root, xyzw.reshape(len(root), -1)], axis=1)


def bench_batched(rows_out: list, agree: list) -> None:
    sk = tree_24()
    rng = np.random.default_rng(0)
    model = data = None
    if pin is not None:
        model, data = pinocchio_model(sk)
    for n in (1, 10, 100, 1_000, 10_000, 100_000):
        q = random_rotations(rng, (n, 24))
        root = rng.normal(size=(n, 3))
        wr, wp = manikin.forward_kinematics(sk, q, root)
        out = (np.empty_like(wr), np.empty_like(wp))
        t_m = time_call(lambda q=q, root=root: manikin.forward_kinematics(sk, q, root))
        t_mo = time_call(lambda q=q, root=root, out=out: manikin.forward_kinematics(
            sk, q, root, out=out))
        row = [f"{n:,}", f"{n / t_m / 1e6:.2f}", f"{n / t_mo / 1e6:.2f}"]
        if n <= 10_000:
            ref = numpy_fk_batched(sk, q, root)
            assert np.allclose(ref[1], wp, atol=1e-12)
            t_np = time_call(lambda q=q, root=root: numpy_fk_batched(sk, q, root))
            row.append(f"{n / t_np / 1e6:.3f}")
        else:
            row.append("")
        if n <= 1_000:
            m = min(n, 100)
            naive = numpy_fk_naive(sk, q[:m], root[:m])
            assert np.allclose(naive[..., :3, 3], wp[:m], atol=1e-12)
            t_nv = time_call(lambda q=q, root=root, m=m: numpy_fk_naive(sk, q[:m], root[:m]),
                             repeats=3) / m
            row.append(f"{1 / t_nv / 1e6:.4f}")
        else:
            row.append("")
        if pin is not None and n <= 10_000:
            cfg = pinocchio_q(q, root)
            pin.forwardKinematics(model, data, cfg[0])
            assert np.allclose(data.oMi[24].translation, wp[0, 23], atol=1e-12)
            agree.append("pinocchio")
            m = min(n, 1000)

            def run_pin(cfg=cfg, m=m):
                for k in range(m):
                    pin.forwardKinematics(model, data, cfg[k])

            t_pin = time_call(run_pin, repeats=3) / m
            row.append(f"{1 / t_pin / 1e6:.2f}")
            row.append(f"{(n / t_m) * t_pin:.1f}x")
        else:
            row += ["", ""]
        rows_out.append(row)


#: interleaved rounds of the same-process comparisons (per-call: calls per round)
ROUNDS = 21
CALLS = 5000


def interleaved(fns: dict, rounds: int, calls: int = 1, clock=None) -> dict:
    """Seconds per call of each of ``fns`` in each of ``rounds`` rounds, the functions taking
    turns inside every round (so a slower or busier stretch of the shared machine falls on all
    of them alike); compare them round by round."""
    clock = clock or CPU
    for fn in fns.values():
        for _ in range(max(1, calls // 10)):
            fn()
    times = {k: [] for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            t0 = clock()
            for _ in range(calls):
                fn()
            times[k].append((clock() - t0) / calls)
    return times


def ratio_summary(num: list, den: list) -> str:
    """Median of the round-by-round ratios ``num / den``, their middle half and range."""
    r = np.array(num) / np.array(den)
    q1, q3 = np.quantile(r, [0.25, 0.75])
    return (f"{np.median(r):.2f}x (middle half {q1:.2f}-{q3:.2f}, range {r.min():.2f}-"
            f"{r.max():.2f}, {len(r)} rounds)")


def bench_latency(rows_out: list) -> None:
    rng = np.random.default_rng(1)
    for label, dofs in (("7-DOF arm", ARM_7), ("17-DOF pelvis-to-wrist", CHAIN_17)):
        sk = chain(dofs, "j")
        q = random_rotations(rng, (len(sk.names),))
        root = np.zeros(3)
        t_m = time_call(lambda sk=sk, q=q, root=root: manikin.forward_kinematics(sk, q, root),
                        repeats=7, clock=CPU)
        q1 = q[None]
        t_np = time_call(lambda sk=sk, q1=q1, root=root: numpy_fk_batched(sk, q1, root),
                         repeats=7)
        model = manikin.FKModel(sk)
        model(q, root)
        assert np.array_equal(model.world_positions, manikin.forward_kinematics(sk, q, root)[1])
        fns = {"FKModel": lambda model=model, q=q, root=root: model(q, root)}
        if pin is not None:
            pmodel, data = pinocchio_model(sk)
            cfg = pinocchio_q(q1, root[None])[0]
            pin.forwardKinematics(pmodel, data, cfg)
            wp = manikin.forward_kinematics(sk, q, root)[1]
            assert np.allclose(data.oMi[len(sk.names)].translation, wp[-1], atol=1e-12)
            fns["pinocchio"] = lambda m=pmodel, d=data, c=cfg: pin.forwardKinematics(m, d, c)
        times = interleaved(fns, ROUNDS, CALLS)
        t_prep = float(np.median(times["FKModel"]))
        row = [label, str(sk.dof), str(len(sk.names)), f"{t_m * 1e6:.2f}",
               f"{t_prep * 1e6:.2f}", f"{t_np * 1e6:.1f}"]
        if pin is not None:
            t_pin = float(np.median(times["pinocchio"]))
            row += [f"{t_pin * 1e6:.2f}", f"{t_pin / t_m:.2f}x",
                    ratio_summary(times["pinocchio"], times["FKModel"])]
        else:
            row += ["", "", ""]
        rows_out.append(row)


@nb.njit(cache=True, nogil=True)
def straightforward_fk(parents, offsets, rotations, roots, out_rotations,
                       out_positions):  # pragma: no cover - compiled
    """The peer of issue 12: a plain numba quaternion kernel writing rotations and positions."""
    for n in range(rotations.shape[0]):
        for c in range(4):
            out_rotations[n, 0, c] = rotations[n, 0, c]
        for c in range(3):
            out_positions[n, 0, c] = roots[n, c]
        for j in range(1, rotations.shape[1]):
            p = parents[j]
            aw, ax, ay, az = (out_rotations[n, p, 0], out_rotations[n, p, 1],
                              out_rotations[n, p, 2], out_rotations[n, p, 3])
            bw, bx, by, bz = (rotations[n, j, 0], rotations[n, j, 1], rotations[n, j, 2],
                              rotations[n, j, 3])
            out_rotations[n, j, 0] = aw * bw - ax * bx - ay * by - az * bz
            out_rotations[n, j, 1] = aw * bx + ax * bw + ay * bz - az * by
            out_rotations[n, j, 2] = aw * by - ax * bz + ay * bw + az * bx
            out_rotations[n, j, 3] = aw * bz + ax * by - ay * bx + az * bw
            vx, vy, vz = offsets[j, 0], offsets[j, 1], offsets[j, 2]
            tx = 2.0 * (ay * vz - az * vy)
            ty = 2.0 * (az * vx - ax * vz)
            tz = 2.0 * (ax * vy - ay * vx)
            out_positions[n, j, 0] = out_positions[n, p, 0] + vx + aw * tx + (ay * tz - az * ty)
            out_positions[n, j, 1] = out_positions[n, p, 1] + vy + aw * ty + (az * tx - ax * tz)
            out_positions[n, j, 2] = out_positions[n, p, 2] + vz + aw * tz + (ax * ty - ay * tx)


#: the calling thread's CPU time: other processes' time slices on the loaded machine do not count
CPU = time.thread_time

CAPTURE = Path(__file__).resolve().parent.parent / "tests/data/bvh/cmu_12_01_walk.bvh"
N_CAPTURE = 100_000
CAPTURE_ROUNDS = 9

def bench_capture() -> list:
    """31-joint CMU capture, 100 000 frames (the clip tiled): one thread against the peer
    (thread CPU time), then two threads against one (wall clock), in interleaved rounds."""
    m = manikin.load_bvh(CAPTURE)
    sk = m.skeleton
    reps = -(-N_CAPTURE // m.n_frames)
    rot = np.ascontiguousarray(np.tile(m.rotations, (reps, 1, 1))[:N_CAPTURE])
    root = np.ascontiguousarray(np.tile(m.root_positions, (reps, 1))[:N_CAPTURE])
    J = len(sk.names)
    peer_r, peer_p = np.empty((N_CAPTURE, J, 4)), np.empty((N_CAPTURE, J, 3))
    straightforward_fk(sk.parents, sk.offsets, rot, root, peer_r, peer_p)
    out_r, out_p = np.empty_like(peer_r), np.empty_like(peer_p)
    manikin.forward_kinematics(sk, rot, root, out=(out_r, out_p))
    assert np.allclose(out_p, peer_p, atol=1e-12) and np.allclose(out_r, peer_r, atol=1e-12)
    pos, pos2 = manikin.forward_positions(sk, rot, root), np.empty_like(peer_p)
    assert np.allclose(pos, out_p, rtol=0, atol=1e-12)
    one = {
        "peer": lambda: straightforward_fk(sk.parents, sk.offsets, rot, root, peer_r, peer_p),
        "fk": lambda: manikin.forward_kinematics(sk, rot, root, out=(out_r, out_p)),
        "pos": lambda: manikin.forward_positions(sk, rot, root, out=pos),
    }
    t = interleaved(one, CAPTURE_ROUNDS, 2)
    rows = []
    for key, label in (("peer", "straightforward numba kernel (rotations + positions, reused "
                                "buffers)"),
                       ("fk", "manikin `forward_kinematics(out=)`"),
                       ("pos", "manikin `forward_positions(out=)`")):
        sec = float(np.median(t[key]))
        rows.append([label, f"{sec * 1e3:.1f}", f"{N_CAPTURE / sec / 1e6:.2f}",
                     "1.00" if key == "peer" else ratio_summary(t["peer"], t[key])])
    two = {"one": lambda: manikin.forward_positions(sk, rot, root, out=pos, threads=1),
           "two": lambda: manikin.forward_positions(sk, rot, root, out=pos2, threads=2)}
    w = interleaved(two, CAPTURE_ROUNDS, 2, clock=time.perf_counter)
    cpu = interleaved(two, 5, 2, clock=time.process_time)  # CPU time of all the threads
    same = bool(np.array_equal(pos, pos2))
    sec = float(np.median(w["two"]))
    rows.append(["manikin `forward_positions(out=, threads=2)`, wall clock, against its own "
                 "one-thread run in the same rounds", f"{sec * 1e3:.1f}",
                 f"{N_CAPTURE / sec / 1e6:.2f}",
                 f"{ratio_summary(w['one'], w['two'])} over one thread; CPU time of both "
                 f"threads {np.median(cpu['two']) / np.median(cpu['one']):.2f}x one thread's; "
                 f"same bits: {'yes' if same else 'NO'}"])
    return rows


STARTUP = """
import time; t0 = time.perf_counter()
import manikin, numpy as np
t1 = time.perf_counter()
sk = manikin.Skeleton([manikin.Joint("a", None, kind="free"), manikin.Joint("b", "a", (0, 1, 0))])
manikin.forward_kinematics(sk, np.tile([1.0, 0, 0, 0], (2, 1)), np.zeros(3))
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def bench_startup() -> list:
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold numba cache (compiles)", "warm numba cache"):
            samples = []
            for _ in range(3 if "warm" in label else 1):
                r = subprocess.run([sys.executable, "-c", STARTUP], env=env, check=True,
                                   capture_output=True, text=True)
                samples.append([float(x) for x in r.stdout.split()])
            imp, first = np.median(np.array(samples), axis=0)
            rows.append([label, f"{imp * 1e3:.0f}", f"{first * 1e3:.0f}"])
    r = subprocess.run([sys.executable, "-c", "import sys, manikin; print(int('numba' in "
                        "sys.modules), int('scipy' in sys.modules))"],
                       check=True, capture_output=True, text=True)
    numba_loaded, scipy_loaded = r.stdout.split()
    rows.append(["`import manikin` loads numba / scipy", numba_loaded == "1", scipy_loaded == "1"])
    return rows


def main(write: bool = False) -> str:
    load_start = os.getloadavg()[0]
    batched, agree, latency = [], [], []
    bench_batched(batched, agree)
    bench_latency(latency)
    capture = bench_capture()
    startup = bench_startup()
    md = [
        "## Forward kinematics",
        "",
        "`python benchmarks/fk.py` — one core (`NUMBA_NUM_THREADS=1`; the `threads=2` row uses",
        "two), float64, random unit quaternions; every implementation is checked against manikin",
        "to 1e-12 before timing.",
        "",
        "### Batched throughput, 24-joint tree (million poses per second)",
        "",
        "`manikin` allocates its outputs per call; `manikin out=` writes into reused buffers;",
        "numpy = vectorised over the batch with a Python loop over joints; naive numpy = Python",
        "loops over poses and joints with 4x4 matrices; pinocchio = `pin.forwardKinematics`",
        "called once per pose from Python (free-flyer + spherical joints); the last column is",
        "manikin (allocating) over pinocchio.",
        "",
        table(["poses", "manikin", "manikin out=", "numpy", "naive numpy", "pinocchio",
               "manikin / pinocchio"], batched),
        "",
        "### Per-call latency, one pose (µs)",
        "",
        "manikin: `forward_kinematics(skeleton, rotations (J, 4), root (3,))` from Python,",
        "validation included; `FKModel(skeleton)` prepared once (like pinocchio's Model/Data",
        "pair) and called as `model(rotations, root)`, filling its reused buffer; pinocchio:",
        "`forwardKinematics(model, data, q)`. Times here and in the one-thread rows below are",
        "the calling thread's CPU time (`time.thread_time`). FKModel and pinocchio take turns",
        f"in {ROUNDS} rounds of {CALLS} calls; the last column is pinocchio's time over",
        "FKModel's, round by round (above 1: FKModel faster).",
        "",
        table(["chain", "DOF", "joints", "manikin", "manikin FKModel", "numpy", "pinocchio",
               "pinocchio / manikin", "pinocchio / FKModel"], latency),
        "",
        "### Batched, 31-joint CMU capture, 100 000 frames (ms per call, M frames/s)",
        "",
        "`tests/data/bvh/cmu_12_01_walk.bvh` tiled to 100 000 frames; the peer is a plain numba",
        "quaternion kernel (in `benchmarks/fk.py`) that writes world rotations and positions into",
        "reused buffers; speed-up = the peer's time over each one's, round by round",
        f"({CAPTURE_ROUNDS} interleaved rounds of 2 calls each). `forward_positions` fuses",
        "multiplies and adds and skips the world rotations of joints without children (7 here)",
        "and the rotation of zero offsets (10 here); it equals `forward_kinematics` up to",
        "rounding (1e-13).",
        "",
        table(["implementation", "ms", "M frames/s", "speed-up over the peer"], capture),
        "",
        "### Import and first call (ms, fresh process)",
        "",
        table(["", "import manikin", "first FK call"], startup),
        "",
        f"Load average {load_start:.1f} at the start of the run, {os.getloadavg()[0]:.1f} at the",
        "end, on 2 cores (a shared",
        "machine: compare ratios within one run, not absolute times).",
        "",
        "Machine:",
        "",
        machine_markdown(),
        "",
    ]
    text = "\n".join(md)
    return publish("Forward kinematics", text, write)


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true",
                        help="also put the section into docs/benchmarks.md")
    main(write=parser.parse_args().write)
