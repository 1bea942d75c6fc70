"""Benchmark of the plate model: assembly + 12-mode eigen-solve, side by side with peers.

Run by hand (not collected by pytest)::

    python tests/bench/bench_plate.py [--repeats 3] [--convergence]

Peers on the same mesh and plate (Table 1, clamped):

* scikit-fem: the same Mindlin sandwich plate assembled with skfem's generic
  ``BilinearForm`` machinery (bilinear ``ElementQuad1`` for w, ROTX, ROTY; selective
  reduced integration of the shear, 1 point, since skfem has no MITC4 element);
* naive: our MITC4 element matrices computed element by element in a Python loop.

Each timing is the median of ``--repeats`` interleaved runs in this process, as wall
time and as process CPU time (the fairer figure on a shared, oversubscribed machine);
all contenders use the same ``scipy.sparse.linalg.eigsh`` shift-invert call for the
12 modes.
"""

import argparse
import os
import platform
import statistics
import time

import numpy as np
import scipy.sparse as sp

from hcdamp.dem.plate import build_plate, sandwich_section, solve_eigen
from hcdamp.dem.plate.mesh import parse_mesh_spec, rectangular_mesh
from hcdamp.dem.plate.mitc4 import element_matrices
from hcdamp.dem.plate.model import _fixed_dofs


def _timed(fn):
    """Run ``fn()``; return (wall s, process CPU s, result)."""
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w, time.process_time() - c, out


def ours(mesh):
    p = build_plate(mesh=mesh)
    return p.fe.K, p.fe.M


def naive(mesh):
    """Same MITC4 matrices, one element at a time, scattered into a COO triplet list."""
    props_mesh = rectangular_mesh(1.4, 1.3, *parse_mesh_spec(mesh))
    s = sandwich_section()
    rows, cols, kv, mv = [], [], [], []
    for e in props_mesh.elements:
        em = element_matrices(props_mesh.nodes[e][None], s)
        d = (3 * e[:, None] + np.arange(3)).ravel()
        r, c = np.meshgrid(d, d, indexing="ij")
        rows.append(r.ravel())
        cols.append(c.ravel())
        kv.append((em["bending"] + em["shear_x"] + em["shear_y"])[0].ravel())
        mv.append(em["mass"][0].ravel())
    n = 3 * props_mesh.n_nodes
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    K = sp.csr_matrix((np.concatenate(kv), (rows, cols)), shape=(n, n))
    M = sp.csr_matrix((np.concatenate(mv), (rows, cols)), shape=(n, n))
    free = np.setdiff1d(np.arange(n), _fixed_dofs(props_mesh, sprung=False))
    return K[free][:, free].tocsr(), M[free][:, free].tocsr()


def skfem_plate(mesh):
    """The same plate with scikit-fem forms (SRI shear)."""
    from skfem import Basis, BilinearForm, ElementQuad1, MeshQuad, asm
    from skfem.helpers import grad

    nx, ny = parse_mesh_spec(mesh)
    s = sandwich_section()
    D, nu, Sx, Sy = s.bending_stiffness, s.poisson, s.shear_stiffness_x, s.shear_stiffness_y
    rho, inertia = s.mass_per_area, s.rotary_inertia
    m = MeshQuad.init_tensor(np.linspace(-0.7, 0.7, nx + 1), np.linspace(-0.65, 0.65, ny + 1))
    e = ElementQuad1() * ElementQuad1() * ElementQuad1()
    full = Basis(m, e, intorder=2)
    reduced = Basis(m, e, quadrature=(np.array([[0.5], [0.5]]), np.array([1.0])))  # 1 point on [0, 1]^2

    @BilinearForm
    def bending(w, rx, ry, v, sx, sy, _):
        # psi = (-ROTY, ROTX); curvatures of trial and test
        kx, ky, kxy = -grad(ry)[0], grad(rx)[1], -grad(ry)[1] + grad(rx)[0]
        lx, ly, lxy = -grad(sy)[0], grad(sx)[1], -grad(sy)[1] + grad(sx)[0]
        return D * (kx * lx + ky * ly + nu * (kx * ly + ky * lx) + (1 - nu) / 2 * kxy * lxy)

    @BilinearForm
    def shear(w, rx, ry, v, sx, sy, _):
        return Sx * (grad(w)[0] + ry) * (grad(v)[0] + sy) + Sy * (grad(w)[1] - rx) * (grad(v)[1] - sx)

    @BilinearForm
    def mass(w, rx, ry, v, sx, sy, _):
        return rho * w * v + inertia * (rx * sx + ry * sy)

    K = asm(bending, full) + asm(shear, reduced)
    M = asm(mass, full)
    free = full.complement_dofs(full.get_dofs())
    return K[free][:, free].tocsr(), M[free][:, free].tocsr()


def eig12(KM):
    return solve_eigen(KM[0], KM[1], 12)[0]


def compare(meshes, repeats):
    """Interleaved repeats (A, B, C, A, B, C, ...) so that load drift hits every contender alike."""
    contenders = [("hcdamp MITC4 (vectorised)", ours), ("scikit-fem SRI", skfem_plate), ("naive loop MITC4", naive)]
    print("mesh     contender                     dofs   assembly wall/cpu s   eigsh12 wall/cpu s   f1, f12 Hz")
    for mesh in meshes:
        runs = {name: [] for name, _ in contenders}
        for _ in range(repeats):
            for name, fn in contenders:
                if fn is naive and parse_mesh_spec(mesh)[0] > 60:
                    continue  # the loop is the point of comparison on the small mesh only
                wa, ca, KM = _timed(lambda: fn(mesh))
                we, ce, f = _timed(lambda: eig12(KM))
                runs[name].append((wa, ca, we, ce, KM[0].shape[0], f))
        for name, r in runs.items():
            if not r:
                continue
            wa, ca, we, ce = (statistics.median(x[i] for x in r) for i in range(4))
            f = r[0][5]
            print(f"{mesh:8s} {name:28s} {r[0][4]:6d}   {wa:8.3f} / {ca:7.3f}    {we:8.3f} / {ce:7.3f}   "
                  f"{f[0]:.2f}, {f[-1]:.2f}", flush=True)


def convergence(meshes):
    print("mesh      dofs  assembly wall/cpu s  eigsh12 wall/cpu s  frequencies (Hz)")
    out = []
    for mesh in meshes:
        wa, ca, p = _timed(lambda: build_plate(mesh=mesh))
        we, ce, f = _timed(lambda: solve_eigen(p.fe.K, p.fe.M, 12)[0])
        out.append((mesh, f))
        print(f"{mesh:8s} {p.free.size:6d} {wa:8.3f} / {ca:7.3f} {we:8.3f} / {ce:7.3f}  " + " ".join(f"{v:.3f}" for v in f),
              flush=True)
    (n1, f1), (n2, f2) = [(parse_mesh_spec(m)[0], f) for m, f in out[-2:]]
    r = (n1 / n2) ** 2
    f0 = (f2 - r * f1) / (1 - r)  # Richardson, O(h^2)
    print("Richardson-extrapolated:", " ".join(f"{v:.2f}" for v in f0))
    for mesh, f in out:
        err = 100 * (f / f0 - 1)
        print(f"{mesh:8s} max error {err.max():.3f} %  per mode " + " ".join(f"{v:.3f}" for v in err))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--convergence", action="store_true", help="also run the mesh convergence study")
    args = ap.parse_args()
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "?")
    print(f"python {platform.python_version()}, nproc {os.cpu_count()}, CPU {cpu}, load {os.getloadavg()}")
    build_plate(mesh="6x6")  # warm imports
    compare(["56x52", "112x104"], args.repeats)
    if args.convergence:
        convergence(["28x26", "42x39", "56x52", "70x65", "84x78", "112x104", "168x156"])


if __name__ == "__main__":
    main()
