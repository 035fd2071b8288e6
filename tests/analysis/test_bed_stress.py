"""Tests of analysis/bed_stress.py on synthetic fields with known stress ratios.

Run with:  /usr/bin/python3 -m unittest discover -s tests/analysis -p test_bed_stress.py
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ANALYSIS = os.path.normpath(os.path.join(HERE, "..", "..", "analysis"))
sys.path.insert(0, ANALYSIS)
import bed_stress  # noqa: E402

D, CX, CZ = 0.005, 0.05, 0.03


def stress_of(p, mu, shape):
    """A stress of pressure p and ratio mu = sqrt(J2)/P: diag(p(1+mu), p, p(1-mu)) has
    deviator diag(mu p, 0, -mu p), J2 = mu^2 p^2; a shear part xz rotates it, J2 the same."""
    s = np.zeros(shape + (6,))
    c, t = np.cos(0.3), np.sin(0.3)   # the principal axes turned by 0.3 rad in the x-z plane
    s[..., 0] = p * (1 + mu * (c * c - t * t))
    s[..., 1] = p
    s[..., 2] = p * (1 - mu * (c * c - t * t))
    s[..., 4] = p * mu * 2 * c * t
    return s


def write_case(folder, mu, velocity, phi=0.6):
    """A case folder whose fields hold stress ratio mu[iz, ix] and in-plane velocity (u, w)."""
    os.makedirs(folder, exist_ok=True)
    x = np.linspace(0.0, 0.1, 61)
    y = np.array([0.001, 0.003])
    z = np.linspace(0.0, 0.06, 37)
    X, Z = np.meshgrid(x, z)
    mu_map = mu(X, Z) * np.ones_like(X)
    stress = stress_of(1000.0 * (1 + Z), mu_map, X.shape)
    u, w = velocity(X, Z)
    vel = np.zeros(X.shape + (3,))
    vel[..., 0], vel[..., 2] = u * np.ones_like(X), w * np.ones_like(X)
    phi_map = phi(X, Z) * np.ones_like(X) if callable(phi) else np.full(X.shape, phi)

    def along_y(a):   # (nz, nx[, k]) -> (nz, ny, nx[, k])
        return np.repeat(a[:, None, ...], y.size, axis=1)

    with h5py.File(os.path.join(folder, "fields.h5"), "w") as fh:
        for name, data in (("x", x), ("y", y), ("z", z), ("stress", along_y(stress)),
                           ("velocity", along_y(vel)), ("solid_fraction", along_y(phi_map)),
                           ("pressure", along_y(stress[..., :3].mean(axis=-1))),
                           ("velocity_grain_frame", along_y(vel))):
            fh.create_dataset(name, data=data)
    with open(os.path.join(folder, "summary.json"), "w", encoding="utf-8") as fh:
        json.dump({"cylinder_diameter_m": D, "cylinder_center_x_m": CX,
                   "cylinder_center_z_m": CZ}, fh)


def radius(X, Z):
    return np.hypot(X - CX, Z - CZ) / D


def simple_shear(X, Z):
    return 2.0 * Z, 0.0 * X


class BedStress(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="bed_stress_")
        self.case = os.path.join(self.tmp, "case")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_a_uniform_stress_ratio_is_found_whatever_the_principal_axes(self):
        write_case(self.case, lambda X, Z: 0.42, simple_shear)
        self.assertAlmostEqual(bed_stress.flow_friction(bed_stress.read_case(self.case)), 0.42, places=12)

    def test_only_the_annulus_about_the_axis_counts(self):
        # 0.4 within 0.6-3 D of the axis; 0.9 inside 0.6 D (the cylinder's cells) and beyond 3 D
        def mu(X, Z):
            r = radius(X, Z)
            return np.where((r > bed_stress.INNER) & (r < bed_stress.OUTER), 0.4, 0.9)
        write_case(self.case, mu, simple_shear)
        self.assertAlmostEqual(bed_stress.flow_friction(bed_stress.read_case(self.case)), 0.4, places=12)

    def test_cells_with_few_grains_are_left_out(self):
        write_case(self.case, lambda X, Z: np.where(X < CX, 0.3, 0.8), simple_shear,
                   phi=lambda X, Z: np.where(X < CX, 0.6, 0.1))
        self.assertAlmostEqual(bed_stress.flow_friction(bed_stress.read_case(self.case)), 0.3, places=12)

    def test_the_cells_weigh_as_they_shear(self):
        # u = (z - cz)^2 / L shears at 2 |z - cz| / L (central differences of a parabola are
        # exact): mu = 0.2 + |z - cz| / L weighted by it, against its plain mean
        L = 0.01

        def mu(X, Z):
            return 0.2 + np.abs(Z - CZ) / L

        write_case(self.case, mu, lambda X, Z: ((Z - CZ) ** 2 / L, 0.0 * X))
        X, Z = np.meshgrid(np.linspace(0.0, 0.1, 61), np.linspace(0.0, 0.06, 37))
        r = radius(X, Z)
        cells = (r > bed_stress.INNER) & (r < bed_stress.OUTER)
        gamma = 2.0 * np.abs(Z - CZ)[cells] / L
        expected = (gamma * mu(X, Z)[cells]).sum() / gamma.sum()
        self.assertAlmostEqual(bed_stress.flow_friction(bed_stress.read_case(self.case)), expected, places=10)
        self.assertGreater(expected - mu(X, Z)[cells].mean(), 0.1)   # the weights matter

    def test_a_bed_carried_rigidly_has_no_flow_friction(self):
        write_case(self.case, lambda X, Z: 0.4, lambda X, Z: (0.02 + 0.0 * X, 0.0 * X))
        with self.assertRaisesRegex(bed_stress.NoBedStress, "shears"):
            bed_stress.flow_friction(bed_stress.read_case(self.case))

    def test_k_far_is_the_lateral_stress_ratio_beyond_six_diameters_along_x(self):
        # sigma_xx / sigma_zz = (1 + mu (c^2 - t^2)) / (1 - mu (c^2 - t^2)) where the stress of
        # ratio mu holds, exactly as a ratio of sums; near the axis (|x - cx| < 6 D) another
        # ratio, which must not count
        c2 = np.cos(0.3) ** 2 - np.sin(0.3) ** 2
        far = lambda X, Z: np.abs(X - CX) / D > bed_stress.FAR_X
        write_case(self.case, lambda X, Z: np.where(far(X, Z), 0.3, 0.6), simple_shear)
        expected = (1 + 0.3 * c2) / (1 - 0.3 * c2)
        self.assertAlmostEqual(bed_stress.lateral_stress_ratio(bed_stress.read_case(self.case)), expected, places=12)
        self.assertGreater(expected, 1.5)

    def test_a_box_too_short_for_the_far_bed_has_no_k_far(self):
        write_case(self.case, lambda X, Z: 0.3, simple_shear,
                   phi=lambda X, Z: np.where(np.abs(X - CX) / D > bed_stress.FAR_X, 0.0, 0.6))
        with self.assertRaisesRegex(bed_stress.NoBedStress, "from the axis along x"):
            bed_stress.lateral_stress_ratio(bed_stress.read_case(self.case))

    def test_the_command_names_a_folder_it_cannot_read(self):
        write_case(self.case, lambda X, Z: 0.35, simple_shear)
        missing = os.path.join(self.tmp, "missing")
        done = subprocess.run(["/usr/bin/python3", os.path.join(ANALYSIS, "bed_stress.py"),
                               self.case, missing], capture_output=True, text=True)
        self.assertEqual(done.returncode, 2)
        self.assertIn("mu_flow 0.3500", done.stdout)
        self.assertIn("K_far", done.stdout)
        self.assertIn("missing", done.stderr)


if __name__ == "__main__":
    unittest.main()
