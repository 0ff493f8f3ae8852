"""Warm per-sample speed of the compiled serial-chain dynamics against Pinocchio (UR5).

Run: python benchmarks/bench_chain.py [--samples 1500000] [--repeat 5]

* ours: :func:`taskenergy.robots.chain.rnea` (and the other per-sample
  functions) called once per sample inside a compiled loop, one core; the
  best and the median of ``--repeat`` warm runs over the same random states.
* ``pin.rnea`` called per sample from a Python loop over 1e4 samples.
* ``pin.rneaInParallel`` (if this Pinocchio build has it) with 1 thread over
  all samples.
"""

from __future__ import annotations

import argparse
import datetime
import statistics
import time

import numba
import numpy as np
import pinocchio as pin
from _common import machine

from taskenergy._jit import kernel
from taskenergy.robots import chain as ch
from taskenergy.robots.card import data_package_roots

def _urdf() -> str:
    """UR5's URDF from example-robot-data, found as the robot cards find it."""
    for root in data_package_roots("example-robot-data"):
        path = root / "robots/ur_description/urdf/ur5_robot.urdf"
        if path.exists():
            return str(path)
    raise SystemExit("example-robot-data not found")


@kernel
def _rnea_loop(c, q, qd, qdd, tau, tau_g):
    w = np.zeros((ch.chain_work_rows(q.shape[1]), ch.CHAIN_WORK_COLS))
    for k in range(q.shape[0]):
        ch.rnea(c, q[k], qd[k], qdd[k], w, tau[k], tau_g[k])


@kernel
def _jacobian_loop(c, q, out):
    w = np.zeros((ch.chain_work_rows(q.shape[1]), ch.CHAIN_WORK_COLS))
    R = np.empty((3, 3))
    p = np.empty(3)
    J = np.empty((6, q.shape[1]))
    for k in range(q.shape[0]):
        ch.tool_jacobian(c, q[k], w, R, p, J)
        out[k] = J.sum() + p[0] + R[2, 2]  # every entry used, so none is optimised away


@kernel
def _bias_loop(c, q, qd, out):
    w = np.zeros((ch.chain_work_rows(q.shape[1]), ch.CHAIN_WORK_COLS))
    b = np.empty(6)
    for k in range(q.shape[0]):
        ch.tool_bias_acceleration(c, q[k], qd[k], w, b)
        out[k] = b.sum()


@kernel
def _crba_loop(c, q, out):
    n = q.shape[1]
    w = np.zeros((ch.chain_work_rows(n), ch.CHAIN_WORK_COLS))
    M = np.empty((n, n))
    for k in range(q.shape[0]):
        ch.crba(c, q[k], w, M)
        out[k] = M.sum()


def _seconds(f, repeat: int) -> tuple[float, float]:
    """(best, median) wall time of ``repeat`` calls of f."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_500_000)
    parser.add_argument("--python-samples", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    numba.set_num_threads(1)

    model = pin.buildModelFromUrdf(_urdf())
    rng = np.random.default_rng(1)
    model.armature = rng.uniform(0.05, 0.5, model.nv)
    data = model.createData()
    c = ch.chain_from_pinocchio(model, "tool0")
    m, n = args.samples, model.nv
    q = rng.uniform(-np.pi, np.pi, (m, n))
    qd = rng.uniform(-3.0, 3.0, (m, n))
    qdd = rng.uniform(-10.0, 10.0, (m, n))
    tau = np.empty((m, n))
    tau_g = np.empty((m, n))
    scalar = np.empty(m)

    print(f"machine: {machine()}, one core; {datetime.datetime.now().isoformat(timespec='seconds')}")
    print(f"numba {numba.__version__}, pinocchio {pin.__version__}, numpy {np.__version__}; UR5, n = {n}")
    print(f"best and median of {args.repeat} warm runs")
    print(f"{'what':44s} {'samples':>9s} {'s best':>8s} {'s median':>9s} {'ns/sample best':>15s} {'median':>7s}")

    def line(what: str, samples: int, seconds: tuple[float, float]) -> None:
        best, med = seconds
        print(f"{what:44s} {samples:9d} {best:8.4f} {med:9.4f} {1e9 * best / samples:15.1f} {1e9 * med / samples:7.1f}")

    # warm up (compile or load from the cache) on a few samples
    _rnea_loop(c, q[:8], qd[:8], qdd[:8], tau[:8], tau_g[:8])
    _jacobian_loop(c, q[:8], scalar[:8])
    _bias_loop(c, q[:8], qd[:8], scalar[:8])
    _crba_loop(c, q[:8], scalar[:8])

    r = args.repeat
    line("taskenergy rnea (+ tau_g), compiled loop", m, _seconds(lambda: _rnea_loop(c, q, qd, qdd, tau, tau_g), r))
    line("taskenergy tool_jacobian (pose + J; + sum)", m, _seconds(lambda: _jacobian_loop(c, q, scalar), r))
    line("taskenergy tool_bias_acceleration (+ sum)", m, _seconds(lambda: _bias_loop(c, q, qd, scalar), r))
    line("taskenergy crba (+ sum)", m, _seconds(lambda: _crba_loop(c, q, scalar), r))

    k = args.python_samples

    def python_loop() -> None:
        for i in range(k):
            pin.rnea(model, data, q[i], qd[i], qdd[i])

    line("pin.rnea per call, Python loop", k, _seconds(python_loop, args.repeat))
    checked = min(1000, q.shape[0])
    err = max(np.abs(pin.rnea(model, data, q[i], qd[i], qdd[i]) - tau[i]).max() for i in range(checked))
    print(f"  max |tau - pin.rnea| over {checked} samples: {err:.2e} N m")

    if hasattr(pin, "rneaInParallel") and hasattr(pin, "ModelPool"):
        pool = pin.ModelPool(model, 1)
        qT, qdT, qddT = q.T, qd.T, qdd.T  # (n, m), Fortran order: Eigen's column per sample, no copy
        tauT = np.empty((n, m), order="F")
        pin.rneaInParallel(1, pool, qT[:, :8], qdT[:, :8], qddT[:, :8], tauT[:, :8])
        parallel = lambda: pin.rneaInParallel(1, pool, qT, qdT, qddT, tauT)  # noqa: E731
        line("pin.rneaInParallel, 1 thread", m, _seconds(parallel, args.repeat))
        print(f"  max |tau - rneaInParallel|: {np.abs(tauT.T - tau).max():.2e} N m")
    else:
        print("pin.rneaInParallel: not in this Pinocchio build")


if __name__ == "__main__":
    main()
