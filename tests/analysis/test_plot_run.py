"""Tests of analysis/plot_run.py on a synthetic run folder.

Run with:  /usr/bin/python3 -m unittest discover -s tests/analysis
"""

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

from png_util import png_size  # tests/analysis is on sys.path

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover
    h5py = None

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.normpath(os.path.join(HERE, "..", "..", "analysis", "plot_run.py"))
FIGURES = ("forces.png", "stress_angular.png", "fields.png")

# Paper-like numbers: d = 1.5 mm, D/d = 3.3, rho_g = 2500, phi = 0.6.
D_GRAIN = 1.5e-3
D_CYL = 3.3 * D_GRAIN
U0 = 0.05
P0 = 2500 * 0.6 * 9.81 * 16 * D_CYL
NX, NY, NZ = 40, 3, 36          # nx != nz so that both layouts are recognisable
CX, CZ = 30e-3, 27e-3


def write_forces(run, columns=None, rows=400):
    columns = columns or ["step", "time_s", "displacement_D", "drag_N", "lift_N",
                          "force_y_N", "contacts"]
    rng = np.random.default_rng(1)
    with open(os.path.join(run, "forces.csv"), "w") as fh:
        fh.write(",".join(columns) + "\n")
        for i in range(rows):
            disp = 6.0 * i / (rows - 1)
            ramp = 1.0 - math.exp(-disp / 0.7)
            values = {
                "step": 1000 * i, "time_s": disp * D_CYL / U0, "displacement_D": disp,
                "drag_N": 0.20 * ramp + 0.02 * rng.standard_normal(),
                "lift_N": 0.03 * ramp + 0.01 * rng.standard_normal(),
                "force_y_N": 0.002 * rng.standard_normal(),
                "contacts": int(20 + 5 * rng.random()),
            }
            fh.write(",".join(repr(values[c]) for c in columns) + "\n")


def write_summary(run, drop=()):
    summary = {
        "mode": "lid_no_gravity", "D_over_d": 3.3, "h_over_D": 16.0, "h_tilde_over_D": 16.0,
        "phi_bulk": 0.6, "rho_bulk": 1500.0, "P0_Pa": P0, "inertial_number": 2.1e-3,
        "drag_N": 0.2, "drag_std_N": 0.02, "lift_N": 0.03, "lift_std_N": 0.01,
        "Cd": 10.2, "lift_over_buoyancy": 28.0, "lift_over_buoyancy_std": 9.0,
        "steady_window_D": 2.0, "particles": 5000, "steps": 400000, "wall_s": 100.0,
        "particle_steps_per_s": 2e7, "threads": 2,
        "cylinder_center_x_m": CX, "cylinder_center_z_m": CZ, "cylinder_diameter_m": D_CYL,
    }
    for k in drop:
        summary.pop(k)
    with open(os.path.join(run, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)


def write_stress(run, columns=None):
    columns = columns or ["theta_rad", "sigma_n_Pa", "sigma_t_Pa", "sigma_n_over_P0"]
    m = 64
    with open(os.path.join(run, "stress_angular.csv"), "w") as fh:
        fh.write(",".join(columns) + "\n")
        for i in range(m):
            th = (i + 0.5) * 2 * math.pi / m
            sn = P0 * max(0.0, 15.0 * math.cos(th)) + 0.3 * P0
            values = {"theta_rad": th, "sigma_n_Pa": sn,
                      "sigma_t_Pa": 0.1 * abs(sn * math.sin(th)), "sigma_n_over_P0": sn / P0}
            fh.write(",".join(repr(values[c]) for c in columns) + "\n")


def synthetic_fields():
    """Potential flow past the cylinder, written in the frame of the far-field grains."""
    dx = 1.5e-3
    x = (np.arange(NX) + 0.5) * dx
    y = (np.arange(NY) + 0.5) * dx
    z = (np.arange(NZ) + 0.5) * dx
    Z, Y, X = np.meshgrid(z, y, x, indexing="ij")        # (nz, ny, nx)
    rx, rz = X - CX, Z - CZ
    r2 = np.maximum(rx ** 2 + rz ** 2, 1e-12)
    a2 = (0.5 * D_CYL) ** 2
    u = U0 * (1 - a2 * (rx ** 2 - rz ** 2) / r2 ** 2)
    w = -U0 * 2 * a2 * rx * rz / r2 ** 2
    inside = r2 < a2
    vel = np.stack([u, np.zeros_like(u), w], axis=-1)
    vel[inside] = 0.0
    grain = vel - np.array([U0, 0.0, 0.0])
    grain[inside] = 0.0
    phi = np.where(inside, 0.0, 0.6)
    pressure = P0 * (1 + 8 * np.exp(-((rx + 0.6 * D_CYL) ** 2 + rz ** 2) / (0.8 * D_CYL) ** 2))
    pressure[inside] = 0.0
    stress = np.zeros(pressure.shape + (6,))
    stress[..., 0:3] = pressure[..., None]
    return dict(x=x, y=y, z=z, solid_fraction=phi, pressure=pressure, velocity=vel,
                velocity_grain_frame=grain, stress=stress)


def write_fields(run, layout="zyx", drop=(), attr=None):
    data = synthetic_fields()
    with h5py.File(os.path.join(run, "fields.h5"), "w") as fh:
        if attr is not None:
            fh.attrs["layout"] = attr
        for name, arr in data.items():
            if name in drop:
                continue
            if layout == "xyz" and arr.ndim >= 3:
                arr = np.swapaxes(arr, 0, 2)
            fh.create_dataset(name, data=arr)


def make_run(run, fields_layout="zyx"):
    write_forces(run)
    write_summary(run)
    write_stress(run)
    if h5py is not None:
        write_fields(run, layout=fields_layout)


def run_script(*args):
    return subprocess.run([sys.executable, SCRIPT] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=300)



class PlotRunTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="plot_run_test_")
        self.run_dir = os.path.join(self.tmp, "run")
        os.mkdir(self.run_dir)
        self.fig_dir = os.path.join(self.run_dir, "figures")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def assertValidPng(self, name):
        path = os.path.join(self.fig_dir, name)
        self.assertTrue(os.path.isfile(path), "%s not written" % name)
        size = png_size(path)
        self.assertIsNotNone(size, "%s is not a PNG" % name)
        self.assertGreater(size[0], 300)
        self.assertGreater(size[1], 200)
        self.assertGreater(os.path.getsize(path), 10000, "%s suspiciously small" % name)

    def assertNoTempFiles(self):
        if os.path.isdir(self.fig_dir):
            left = [f for f in os.listdir(self.fig_dir) if not f.endswith(".png")]
            self.assertEqual(left, [], "temporary files left behind")

    @unittest.skipIf(h5py is None, "h5py not installed")
    def test_all_three_figures(self):
        make_run(self.run_dir)
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 0, res.stderr)
        for name in FIGURES:
            self.assertValidPng(name)
        self.assertNoTempFiles()
        # lid_no_gravity: the Eq. (4) integral of the synthetic profile
        # (1/pi) * int (15 cos+ + 0.3) sin^2 = 10/pi + 0.3 = 3.483 (midpoint rule: 3.487)
        self.assertIn("Eq. (4) lift/buoyancy predicted from this g = 0 profile = 3.487",
                      res.stdout)
        # a second run replaces the figures in place
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertEqual(sorted(os.listdir(self.fig_dir)), sorted(FIGURES))

    @unittest.skipIf(h5py is None, "h5py not installed")
    def test_fields_in_xyz_order(self):
        make_run(self.run_dir, fields_layout="xyz")
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertValidPng("fields.png")

    @unittest.skipIf(h5py is None, "h5py not installed")
    def test_fields_layout_attribute_checked(self):
        make_run(self.run_dir)
        write_fields(self.run_dir, layout="zyx", attr="xyz")  # attribute contradicts shapes
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("layout", res.stderr)

    def test_missing_inputs_are_skipped(self):
        write_forces(self.run_dir)
        write_summary(self.run_dir)
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertValidPng("forces.png")
        for name in ("stress_angular.png", "fields.png"):
            self.assertFalse(os.path.exists(os.path.join(self.fig_dir, name)))
        self.assertIn("skipping stress_angular.png", res.stdout)
        self.assertIn("skipping fields.png", res.stdout)

    def test_without_summary(self):
        write_forces(self.run_dir)
        write_stress(self.run_dir)
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertValidPng("forces.png")
        self.assertValidPng("stress_angular.png")

    def test_empty_run_dir(self):
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertFalse(os.path.exists(self.fig_dir))

    def test_run_dir_does_not_exist(self):
        missing = os.path.join(self.tmp, "no_such_run")
        res = run_script(missing)
        self.assertEqual(res.returncode, 2)
        self.assertIn("does not exist", res.stderr)

    def test_forces_missing_column(self):
        make_run(self.run_dir)
        write_forces(self.run_dir, columns=["step", "time_s", "displacement_D", "drag_N",
                                            "force_y_N", "contacts"])
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("forces.csv", res.stderr)
        self.assertIn("lift_N", res.stderr)
        self.assertFalse(os.path.exists(self.fig_dir), "nothing is written on bad input")

    def test_stress_missing_column(self):
        write_stress(self.run_dir, columns=["theta_rad", "sigma_n_Pa", "sigma_t_Pa"])
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("stress_angular.csv", res.stderr)
        self.assertIn("sigma_n_over_P0", res.stderr)

    def test_non_numeric_value(self):
        write_forces(self.run_dir)
        with open(os.path.join(self.run_dir, "forces.csv"), "a") as fh:
            fh.write("1,2,3,oops,5,6,7\n")
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("drag_N", res.stderr)

    def test_short_row(self):
        write_forces(self.run_dir)
        with open(os.path.join(self.run_dir, "forces.csv"), "a") as fh:
            fh.write("1,2,3\n")
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("forces.csv: data row 402", res.stderr)

    def test_summary_missing_key(self):
        write_forces(self.run_dir)
        write_summary(self.run_dir, drop=("steady_window_D",))
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("steady_window_D", res.stderr)

    @unittest.skipIf(h5py is None, "h5py not installed")
    def test_fields_missing_dataset(self):
        write_summary(self.run_dir)
        write_fields(self.run_dir, drop=("velocity_grain_frame",))
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("velocity_grain_frame", res.stderr)

    @unittest.skipIf(h5py is None, "h5py not installed")
    def test_fields_wrong_shape(self):
        write_summary(self.run_dir)
        write_fields(self.run_dir)
        with h5py.File(os.path.join(self.run_dir, "fields.h5"), "r+") as fh:
            del fh["pressure"]
            fh.create_dataset("pressure", data=np.zeros((NZ, NY, NX + 1)))
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("pressure", res.stderr)


if __name__ == "__main__":
    unittest.main()
