"""ParaView opens what a study writes (Debian's python3-paraview; Xvfb for the rendering).

A tiny lid-mode study with particle snapshots is run with the granlift binary (path in the
GRANLIFT_BINARY environment variable); ParaView's XDMF reader must then see, in
snapshots.xdmf, one time step per snapshot with every grain as a point and its arrays, and in
fields.xdmf the rectilinear grid of the config with the field arrays; a render of the grains as
spheres scaled by their diameter (under xvfb-run) must show them.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
# The tiny study of the tests, with a snapshot every 1000 drive steps (set on the command line).
CONFIG = os.path.normpath(os.path.join(HERE, '..', 'data', 'tiny_lid_study.toml'))

# Run inside ParaView's Python: prints a JSON line with what the readers see, renders a PNG.
PROBE = r"""
import json, sys
import paraview.simple as ps
from paraview import servermanager as sm
run, png = sys.argv[1], sys.argv[2]
out = {}
r = ps.XDMFReader(FileNames=[run + '/snapshots.xdmf'])
r.UpdatePipelineInformation()
out['times'] = list(r.TimestepValues)
r.UpdatePipeline(r.TimestepValues[-1])
d = sm.Fetch(r)
out['points'] = d.GetNumberOfPoints()
pd = d.GetPointData()
out['arrays'] = [pd.GetArrayName(k) for k in range(pd.GetNumberOfArrays())]
out['diameter_range'] = list(pd.GetArray('diameter').GetRange())
f = ps.XDMFReader(FileNames=[run + '/fields.xdmf'])
f.UpdatePipeline()
fd = sm.Fetch(f)
out['field_points'] = fd.GetNumberOfPoints()
out['field_dims'] = list(fd.GetDimensions())
fp = fd.GetPointData()
out['field_arrays'] = [fp.GetArrayName(k) for k in range(fp.GetNumberOfArrays())]
out['solid_fraction_range'] = list(fp.GetArray('solid_fraction').GetRange())
v = ps.CreateRenderView()
v.ViewSize = [320, 240]
v.Background = [1, 1, 1]
v.OrientationAxesVisibility = 0
try:
    v.UseColorPaletteForBackground = 0
except AttributeError:
    pass
g = ps.Glyph(Input=r, GlyphType='Sphere')
g.ScaleArray = ['POINTS', 'diameter']
g.ScaleFactor = 1.0
ps.Show(g, v)
ps.ResetCamera(v)
ps.Render(v)
ps.SaveScreenshot(png, v)
print('PROBE ' + json.dumps(out))
"""


def start_xvfb():
    """A virtual X server for ParaView's render window; returns (process, display) or None.
    -noreset: without it the server resets when its first client disconnects, and a render
    window opened during the reset fails ("bad X server connection")."""
    xvfb = shutil.which('Xvfb')
    if not xvfb:
        return None
    read_end, write_end = os.pipe()
    proc = subprocess.Popen([xvfb, '-displayfd', str(write_end), '-screen', '0', '1024x768x24',
                             '-nolisten', 'tcp', '-noreset'], pass_fds=(write_end,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_end)
    number = b''
    with os.fdopen(read_end, 'rb') as f:  # the server writes its display number once ready
        while not number.endswith(b'\n'):
            c = f.read(1)
            if not c:
                break
            number += c
    if not number.strip():
        proc.kill()
        return None
    return proc, ':' + number.decode().strip()


class ParaViewOpensStudyOutput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.binary = os.environ.get('GRANLIFT_BINARY', '')
        if not cls.binary or not os.path.exists(cls.binary):
            raise unittest.SkipTest('GRANLIFT_BINARY not set')
        cls.tmp = tempfile.mkdtemp(prefix='granlift_paraview_')
        cls.run_dir = os.path.join(cls.tmp, 'run')
        done = subprocess.run([cls.binary, 'run', CONFIG, '--out', cls.run_dir, '--threads', '1',
                               '--set', 'output.snapshot_every=1000'],
                              capture_output=True, text=True, timeout=600)
        if done.returncode != 0:
            raise RuntimeError('granlift failed: ' + done.stderr[-2000:])
        with open(os.path.join(cls.run_dir, 'summary.json')) as f:
            cls.summary = json.load(f)
        cls.png = os.path.join(cls.tmp, 'grains.png')
        env = dict(os.environ)
        cls.xvfb = start_xvfb()
        if cls.xvfb:
            env['DISPLAY'] = cls.xvfb[1]
        probe = subprocess.run([sys.executable, '-c', PROBE, cls.run_dir, cls.png], env=env,
                               capture_output=True, text=True, timeout=300)
        lines = [l for l in probe.stdout.splitlines() if l.startswith('PROBE ')]
        if not lines:
            raise RuntimeError('ParaView probe failed:\n' + probe.stdout[-2000:] +
                               probe.stderr[-4000:])
        cls.seen = json.loads(lines[-1][len('PROBE '):])

    @classmethod
    def tearDownClass(cls):
        if getattr(cls, 'xvfb', None):
            cls.xvfb[0].terminate()
            cls.xvfb[0].wait(timeout=30)
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_snapshots_are_a_time_series_of_every_grain(self):
        drive_steps = self.summary['drive_steps']
        expected = drive_steps // 1000 + 1  # at the start, then every 1000 drive steps
        self.assertEqual(len(self.seen['times']), expected)
        self.assertAlmostEqual(self.seen['times'][1], 1000 * self.summary['dt_s'], places=12)
        self.assertEqual(self.seen['points'], self.summary['particles'])
        for name in ('velocity', 'angular_velocity', 'force', 'diameter', 'id', 'group'):
            self.assertIn(name, self.seen['arrays'])
        d = 1.5e-3
        self.assertAlmostEqual(self.seen['diameter_range'][0], d, places=12)
        self.assertAlmostEqual(self.seen['diameter_range'][1], d, places=12)

    def test_fields_are_the_configured_grid(self):
        self.assertEqual(self.seen['field_dims'], [10, 2, 20])
        self.assertEqual(self.seen['field_points'], 400)
        for name in ('solid_fraction', 'pressure', 'velocity', 'velocity_grain_frame',
                     'stress_xx', 'stress_zz', 'stress_xz'):
            self.assertIn(name, self.seen['field_arrays'])
        lo, hi = self.seen['solid_fraction_range']
        self.assertGreaterEqual(lo, 0.0)
        self.assertGreater(hi, 0.4)
        self.assertLess(hi, 0.8)

    def test_render_shows_the_grains(self):
        import matplotlib.image
        img = matplotlib.image.imread(self.png)
        self.assertEqual(img.shape[:2], (240, 320))
        rgb = img[..., :3]
        not_white = (rgb.min(axis=2) < 0.9).mean()
        self.assertGreater(not_white, 0.05, 'the spheres cover some of the view')
        self.assertLess(not_white, 0.95, 'and not all of it')


if __name__ == '__main__':
    unittest.main()
