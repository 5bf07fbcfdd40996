"""Shared set-ups for the SPH target tests (elastic materials, small targets, measurements)."""

import numpy as np

from sph import Boundary, Particles, Target, lattice
from sph.materials import ElasticParams

K_PAPER = 16e9       # HJC elastic bulk modulus K_e = p_crush / mu_crush [Pa]
G_PAPER = 14.86e9    # shear modulus [Pa]
RHO_PAPER = 2440.0   # [kg/m^3]


def paper_elastic() -> ElasticParams:
    """Elastic material with the paper's K_e = 16 GPa, G = 14.86 GPa, rho0 = 2440 (c_L = 3831 m/s)."""
    e = 9.0 * K_PAPER * G_PAPER / (3.0 * K_PAPER + G_PAPER)
    nu = (3.0 * K_PAPER - 2.0 * G_PAPER) / (2.0 * (3.0 * K_PAPER + G_PAPER))
    return ElasticParams(rho0=RHO_PAPER, E=e, nu=nu)


def block(radius, thickness, dx, mat, geometry="axisymmetric", origin=(0.0, 0.0)) -> Particles:
    """Particles of a uniform lattice at rest."""
    lat = lattice.uniform(radius, thickness, dx, geometry=geometry, origin=origin)
    return Particles.from_lattice(lat, mat, geometry)


def flat_wall(width, dx, layers=3):
    """Wall particles (sph.wall) of a flat wall at rest under z = 0: ``layers`` rows at depths
    (k + 1/2) dx, spaced dx over [0, width] [m], normal +z, areas dx^2. Returns the
    ``Target(wall=...)`` tuple (x (K, 2), v (K, 2), normal (K, 2), area (K,), dx (K,))."""
    r = np.arange(0.5, round(width / dx)) * dx
    x = np.array([[ri, -(k + 0.5) * dx] for k in range(layers) for ri in r])
    n = len(x)
    return (x, np.zeros((n, 2)), np.tile([0.0, 1.0], (n, 1)), np.full(n, dx * dx),
            np.full(n, dx))


def join(a: Particles, b: Particles) -> Particles:
    """Concatenate two particle sets."""
    return Particles(*(np.concatenate([fa, fb]) for fa, fb in zip(a, b)))


def row_profile(x, f, dx):
    """Mean of f over rows of spacing dx: (z centres, means) for occupied rows."""
    k = np.round(x[:, 1] / dx - 0.5).astype(int)
    k -= k.min()
    cnt = np.bincount(k)
    ok = cnt > 0
    zc = np.bincount(k, x[:, 1])[ok] / cnt[ok]
    fm = np.bincount(k, f)[ok] / cnt[ok]
    return zc, fm


def rear_wave_run(geometry, dx=1e-3, length=0.2, radius=6e-3, v0=10.0, t_end=35e-6,
                  every=50, numerics=None):
    """A column moving at +v0 in z whose rear row is held fixed, laterally confined.

    A uniaxial-strain compression wave runs from the rear (z = length) towards z = 0 with speed
    c_L and stress sigma_zz = -rho c_L v0 behind it. Returns (target, times, fronts) with the
    front (row-mean v_z = v0/2, interpolated) position [m] every `every` steps.
    """
    mat = paper_elastic()
    parts = block(radius, length, dx, mat, geometry)
    parts.v[:, 1] = v0
    tgt = Target(parts, mat, numerics=numerics, boundary=Boundary(outer="confined", rear="fixed"),
                 geometry=geometry)
    times, fronts = [], []
    while tgt.t < t_end:
        tgt.step()
        if tgt.n_steps % every == 0:
            times.append(tgt.t)
            fronts.append(wave_front(tgt, dx, v0))
    return tgt, np.array(times), np.array(fronts)


def wave_front(tgt, dx, v0):
    """Position [m] where the row-mean v_z falls to v0/2, searching from the rear."""
    zc, vm = row_profile(tgt.state.x, tgt.state.v[:, 1], dx)
    k = int(np.where(vm > 0.5 * v0)[0].max())
    f = (vm[k] - 0.5 * v0) / (vm[k] - vm[k + 1])
    return zc[k] + f * (zc[k + 1] - zc[k])
