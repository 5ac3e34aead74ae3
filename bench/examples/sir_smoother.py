#!/usr/bin/env python3
"""A sampling-importance-resampling particle smoother over nsfg's JSON export.

An example external estimator for `nsfg bench` (README "Benchmark your
estimator"), written with numpy only. It reads the problem in the JSON form
of `nsfg export --format json` (docs/FORMATS.md section 7) and writes
equal-weight posterior samples to OUT/samples.csv.

    python3 sir_smoother.py PROBLEM.json OUT_DIR [--seed S] [--particles N]

The algorithm: particles are whole trajectories. Factors are taken in file
order. A factor that introduces a variable samples it (a prior samples its
variable from the prior; an SE(2) relative factor composes its measurement
with a noise draw, X_j = X_i M Exp(e); a range factor puts a new landmark on
a random point of the range circle around the pose). A factor whose
variables all exist multiplies the particles' weights by its density. The
proposal of a landmark on a ring has density N(rho; r, sigma) / (2 pi |rho|)
in (x, y), so its weight carries 2 pi |rho|; the other proposals are the
factors' own densities, whose weights are 1. Whenever the effective sample
size drops below half the particles, they are resampled (systematic
resampling), and at the end the trajectories are resampled to equal weights.
This is exact importance sampling of the posterior with resampling; with
few particles and informative ranges it degenerates (few distinct
trajectories), which the benchmark's distances show.

Factor classes handled (docs/MODEL.md section 3): UnarySE2ApproximateGaussianPriorFactor,
SE2RelativeGaussianLikelihoodFactor, SE2R2RangeGaussianLikelihoodFactor,
UnaryR2GaussianPriorFactor, R2RangeGaussianLikelihoodFactor. Any other class
is refused (exit status 2, the class named on stderr).
"""
import argparse
import json
import math
import os
import sys

import numpy as np

SUPPORTED = ("UnarySE2ApproximateGaussianPriorFactor", "SE2RelativeGaussianLikelihoodFactor",
             "SE2R2RangeGaussianLikelihoodFactor", "UnaryR2GaussianPriorFactor",
             "R2RangeGaussianLikelihoodFactor")


def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def se2_exp(v):
    """Exp of tangent vectors v (n x 3) -> poses (n x 3), docs/MODEL.md 1.3."""
    vx, vy, w = v[:, 0], v[:, 1], v[:, 2]
    small = np.abs(w) < 1e-10
    ws = np.where(small, 1.0, w)
    s, c = np.sin(ws), np.cos(ws)
    tx = np.where(small, vx, (s * vx - (1.0 - c) * vy) / ws)
    ty = np.where(small, vy, ((1.0 - c) * vx + s * vy) / ws)
    return np.stack([tx, ty, wrap(w)], axis=1)


def se2_compose(a, b):
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    return np.stack([a[:, 0] + c * b[:, 0] - s * b[:, 1],
                     a[:, 1] + s * b[:, 0] + c * b[:, 1], wrap(a[:, 2] + b[:, 2])], axis=1)


def se2_inverse(a):
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    return np.stack([-(c * a[:, 0] + s * a[:, 1]), -(-s * a[:, 0] + c * a[:, 1]), wrap(-a[:, 2])],
                    axis=1)


def covariance(params, n):
    if "covariance" in params:
        return np.array(params["covariance"], dtype=float).reshape(n, n)
    key = "information" if "information" in params else "precision"
    return np.linalg.inv(np.array(params[key], dtype=float).reshape(n, n))


def log_n1(e, sigma):
    return -0.5 * (e / sigma) ** 2 - 0.5 * math.log(2.0 * math.pi) - math.log(sigma)


def fail(message):
    print("sir_smoother.py: " + message, file=sys.stderr)
    sys.exit(2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("problem")
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--particles", type=int, default=20000)
    a = ap.parse_args()
    with open(a.problem) as f:
        problem = json.load(f)
    if problem.get("schema") != "nsfg.problem/1":
        fail(a.problem + ": expected the schema nsfg.problem/1 (nsfg export --format json)")
    rng = np.random.default_rng(a.seed)
    n = a.particles
    space = {v["name"]: v["space"] for v in problem["variables"]}
    for name, sp in space.items():
        if sp not in ("SE2", "R2"):
            fail("variable %s has space %s; only SE2 and R2 are handled" % (name, sp))
    x = {}  # name -> n x dim particle values
    logw = np.zeros(n)
    resamples = 0

    def resample_if_needed(force=False):
        nonlocal logw, resamples
        w = np.exp(logw - logw.max())
        w /= w.sum()
        ess = 1.0 / np.sum(w ** 2)
        if not force and ess >= 0.5 * n:
            return
        positions = (rng.random() + np.arange(n)) / n
        idx = np.minimum(np.searchsorted(np.cumsum(w), positions), n - 1)
        for k in x:
            x[k] = x[k][idx]
        logw = np.zeros(n)
        resamples += 1

    for f in problem["factors"]:
        cls, keys, p = f["class"], f["variables"], f["params"]
        if cls not in SUPPORTED or p is None:
            fail("factor %s (%s) is not handled (handled: %s)" % (cls, ", ".join(keys), ", ".join(SUPPORTED)))
        new = [k for k in keys if k not in x]
        if cls == "UnarySE2ApproximateGaussianPriorFactor":
            mean = np.array(p["mean"], dtype=float)
            sigma = covariance(p, 3)
            if new:
                e = rng.multivariate_normal(np.zeros(3), sigma, size=n)
                x[keys[0]] = se2_compose(np.tile(mean, (n, 1)), se2_exp(e))
            else:
                fail("a second SE2 prior on %s is not handled" % keys[0])
        elif cls == "UnaryR2GaussianPriorFactor":
            mean = np.array(p["mean"], dtype=float)
            sigma = covariance(p, 2)
            if new:
                x[keys[0]] = rng.multivariate_normal(mean, sigma, size=n)
            else:
                d = x[keys[0]] - mean
                logw += -0.5 * np.einsum("ni,ij,nj->n", d, np.linalg.inv(sigma), d)
        elif cls == "SE2RelativeGaussianLikelihoodFactor":
            m = np.tile(np.array(p["measurement"], dtype=float), (n, 1))
            sigma = covariance(p, 3)
            xi, xj = keys
            if len(new) == 2:
                fail("factor %s (%s) names two variables no earlier factor introduced" % (cls, ", ".join(keys)))
            if new == [xj]:
                e = rng.multivariate_normal(np.zeros(3), sigma, size=n)
                x[xj] = se2_compose(se2_compose(x[xi], m), se2_exp(e))
            elif new == [xi]:
                e = rng.multivariate_normal(np.zeros(3), sigma, size=n)
                x[xi] = se2_compose(x[xj], se2_inverse(se2_compose(m, se2_exp(e))))
            else:
                fail("a loop closure (%s, %s) is not handled by this example" % (xi, xj))
        else:  # range factors
            r, s = float(p["range"]), float(p["sigma"])
            if len(new) == 2:
                fail("factor %s (%s) names two variables no earlier factor introduced" % (cls, ", ".join(keys)))
            if new:
                child = new[0]
                parent = keys[1] if child == keys[0] else keys[0]
                if space[child] != "R2":
                    fail("a range factor introducing the pose %s is not handled" % child)
                rho = r + s * rng.standard_normal(n)
                phi = rng.uniform(-math.pi, math.pi, size=n)
                c = x[parent][:, :2]
                x[child] = c + np.stack([rho * np.cos(phi), rho * np.sin(phi)], axis=1)
                logw += np.log(2.0 * math.pi * np.abs(rho) + 1e-300)
            else:
                d = np.linalg.norm(x[keys[0]][:, :2] - x[keys[1]][:, :2], axis=1)
                logw += log_n1(d - r, s)
        resample_if_needed()
    missing = [v for v in space if v not in x]
    if missing:
        fail("no factor introduces " + ", ".join(missing))
    resample_if_needed(force=True)
    columns = problem["columns"]
    rows = []
    for v in problem["variables"]:
        rows.append(x[v["name"]])
    out = np.concatenate(rows, axis=1)
    assert out.shape[1] == len(columns)
    os.makedirs(a.out, exist_ok=True)
    tmp = os.path.join(a.out, ".samples.csv.tmp")
    np.savetxt(tmp, out, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    os.replace(tmp, os.path.join(a.out, "samples.csv"))
    print("sir_smoother.py: %d particles, %d resampling steps, %d distinct trajectories"
          % (n, resamples, len(np.unique(out, axis=0))), file=sys.stderr)


if __name__ == "__main__":
    main()
