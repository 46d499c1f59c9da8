"""tests/test_python.py - the Python module (python/ripples) against the
library and the CLI: bit for bit the same run as `ripples run`, the heights
view is the live lattice without a copy, a checkpoint round trip, errors as
exceptions with the library's message, the run-folder readers.
Run by tests/python.sh (RIPPLES_BIN: the ripples binary of the same build)."""
import configparser
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import ripples

BIN = os.environ.get("RIPPLES_BIN", "build/ripples")
KEYS = dict(model="sca", size=(40, 24), seed=3, iters=400000)


def cli_run(out, *args):
    """Runs `ripples run` into out; returns its summary.ini as a dict."""
    subprocess.run([BIN, "run", "--quiet", "--frames", "0", "--out", out, *args], check=True,
                   stdout=subprocess.DEVNULL)
    cp = configparser.ConfigParser()
    cp.read(os.path.join(out, "summary.ini"))
    return dict(cp[cp.sections()[0]])


class TestSim(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_bit_identical_to_cli(self):
        for scheme in ("serial", "coloured"):
            for model in ("no", "sca"):
                with self.subTest(scheme=scheme, model=model):
                    out = os.path.join(self.dir, f"{model}-{scheme}")
                    summ = cli_run(out, "--model", model, "--scheme", scheme, "--size", "40x24",
                                   "--seed", "3", "--iters", "4e5", "--threads", "2")
                    s = ripples.Sim(model=model, size=(40, 24), seed=3, iters=4e5,
                                    scheme=scheme, threads=1)
                    s.advance(400000)
                    self.assertEqual(s.checksum, summ["checksum"])
                    final = np.load(os.path.join(out, "final.npy"))
                    self.assertTrue(np.array_equal(s.heights_copy(), final))
                    self.assertEqual(s.t, 400000)
                    c = s.counters()
                    self.assertEqual(c["t"], 400000)
                    self.assertEqual(c["topples"], int(summ["topples"]))
                    self.assertFalse(c["blown"] or c["unstable"])
                    st = s.stats()
                    self.assertTrue(st["finite"])
                    self.assertAlmostEqual(st["relief"], st["hmax"] - st["hmin"], places=12)
                    self.assertEqual(st["hmax"], float(final.max()))
                    if model == "sca":
                        self.assertEqual(c["quiet"], int(summ["quiet_iterations"]))
                        self.assertEqual(sum(c["size"]), c["cascades"])

    def test_geometry(self):
        s = ripples.Sim(**KEYS)
        g = s.geometry()
        self.assertEqual(g["bands"], int(s.get("bands")))
        self.assertTrue(g["bands"] >= 2 and g["margin"] >= 1 and g["phase_len"] > 0)
        self.assertIn(g["lanes"], (1, 4, 8))
        s.advance(1000)
        self.assertEqual(s.geometry(), g)
        off = ripples.Sim(simd="off", **KEYS)
        self.assertEqual(off.geometry()["lanes"], 1)
        ser = ripples.Sim(scheme="serial", **{k: v for k, v in KEYS.items() if k != "scheme"})
        with self.assertRaises(ValueError):
            ser.geometry()

    def test_heights_view(self):
        s = ripples.Sim(**KEYS)
        h = s.heights
        self.assertEqual(h.shape, (24, 40))
        self.assertFalse(h.flags.writeable)
        self.assertFalse(h.flags.owndata)
        with self.assertRaises(ValueError):
            h[0, 0] = 1.0
        before = h.copy()
        s.advance(100000)
        # the same view shows the advanced lattice: it is the lattice, not a copy
        self.assertFalse(np.array_equal(h, before))
        self.assertTrue(np.array_equal(h, s.heights_copy()))
        s.close()  # the view keeps the lattice alive, the Sim is done
        self.assertTrue(np.isfinite(h).all())
        with self.assertRaises(ripples.RipplesError):
            s.advance(200000)
        with ripples.Sim(**KEYS) as s2:
            h2 = s2.heights
        del s2
        self.assertEqual(h2.shape, (24, 40))

    def test_analyze(self):
        s = ripples.Sim(**KEYS)
        s.advance(400000)
        a = ripples.analyze(s.heights)
        b = s.analyze()
        for k in ("wavelength", "density", "sigma", "kinks", "relief", "crests"):
            self.assertIn(k, a)
        self.assertEqual(a["W"], 40)
        self.assertEqual(a["wavelength"], b["wavelength"])
        # the CLI's analyze prints the same numbers for the same array
        path = os.path.join(self.dir, "h.npy")
        np.save(path, s.heights_copy())
        txt = subprocess.run([BIN, "analyze", path], check=True, capture_output=True,
                             text=True).stdout
        cli = dict(line.split(" = ", 1) for line in txt.splitlines() if " = " in line)
        self.assertEqual(float(cli["wavelength"]), float(f"{a['wavelength']:.6g}"))
        self.assertEqual(int(cli["kinks"]), a["kinks"])
        with self.assertRaises(ValueError):
            ripples.analyze(np.zeros(5))

    def test_checkpoint_round_trip(self):
        one = ripples.Sim(**KEYS, scheme="coloured")
        one.advance(400000)
        s = ripples.Sim(**KEYS, scheme="coloured")
        s.advance(200000)
        path = os.path.join(self.dir, "run.ckpt")
        s.save(path)
        s2 = ripples.Sim.load(path, threads=2)
        self.assertEqual(s2.t, s.t)
        self.assertTrue(np.array_equal(s2.heights, s.heights))
        s2.advance(400000)
        self.assertEqual(s2.checksum, one.checksum)
        # the CLI continues a checkpoint the module wrote, and the other way round
        out = os.path.join(self.dir, "cli")
        summ = cli_run(out, "--restart", path)
        self.assertEqual(summ["checksum"], one.checksum)
        with self.assertRaises(ValueError) as e:
            ripples.Sim.load(path, delta=3)
        self.assertIn("delta", str(e.exception))
        with open(path, "r+b") as f:
            f.truncate(500)
        with self.assertRaises(OSError) as e:
            ripples.Sim.load(path)
        self.assertIn("truncated", str(e.exception))

    def test_bad_key_value_error(self):
        with self.assertRaises(ValueError) as e:
            ripples.Sim(delat=3)
        self.assertIn("delat", str(e.exception))
        with self.assertRaises(ValueError) as e:
            ripples.Sim(D=5)
        self.assertIn("D = 5 is out of range", str(e.exception))
        s = ripples.Sim(**KEYS)
        with self.assertRaises(ValueError) as e:
            s.advance(10**9)
        self.assertIn("past iters", str(e.exception))
        with self.assertRaises(ripples.BlowupError):
            ripples.Sim(model="no", scheme="sync", D=1.5, size=(16, 16), iters=1e7).advance(1e7)

    def test_progress_stops(self):
        s = ripples.Sim(size=(64, 32), iters=1e6, seed=2)
        seen = []
        s.advance(1e6, progress=lambda t, target: seen.append(t) or True)
        self.assertEqual(len(seen), 1)
        self.assertLess(s.t, 1000000)
        def interrupt(t, target):
            raise KeyboardInterrupt
        with self.assertRaises(KeyboardInterrupt):
            s.advance(1e6, progress=interrupt)
        s.advance(1e6)
        ref = ripples.Sim(size=(64, 32), iters=1e6, seed=2)
        ref.advance(1e6)
        self.assertEqual(s.checksum, ref.checksum)

    def test_read_run(self):
        out = os.path.join(self.dir, "r")
        cli_run(out, "--size", "40x24", "--iters", "2e5", "--set", "snapshots=3",
                "--scheme", "serial")
        r = ripples.read_run(out, pandas=False)
        self.assertEqual(r["params"]["W"], 40)
        self.assertEqual(r["summary"]["t"], 200000)
        self.assertEqual(r["final"].shape, (24, 40))
        self.assertEqual(r["snapshots"].shape, (3, 24, 40))
        self.assertEqual(list(r["snapshot_t"]), [0, 100000, 200000])
        self.assertTrue(np.array_equal(r["snapshots"][-1], r["final"]))
        self.assertEqual(r["series"]["t"][-1], 200000)
        self.assertIn("wavelength", r["observables"].dtype.names)

    def test_read_results(self):
        out = os.path.join(self.dir, "sw")
        subprocess.run([BIN, "sweep", "--out", out, "--set", "iters=2e4", "--set", "W=20",
                        "--set", "H=16", "--set", "frames=0", "--grid", "delta=5,10",
                        "--seeds", "1"], check=True, stdout=subprocess.DEVNULL)
        r = ripples.read_results(out, pandas=False)
        self.assertEqual(list(r["delta"]), [5, 10])
        self.assertEqual(list(r["status"]), ["ok", "ok"])
        self.assertTrue(np.all(r["wavelength"] > 0))
        # every INI file the sweep and its runs wrote opens in configparser
        for name in ("sweep.ini", "base.ini", "runs/0000.status", "runs/0000/params.ini",
                     "runs/0000/summary.ini"):
            cp = configparser.ConfigParser(interpolation=None)
            cp.read(os.path.join(out, name))
            self.assertTrue(cp.sections(), name)


def main():
    suite = unittest.defaultTestLoader.loadTestsFromModule(sys.modules[__name__])
    res = unittest.TextTestRunner(verbosity=2, stream=sys.stdout).run(suite)
    bad = len(res.failures) + len(res.errors)
    print(f"{res.testsRun - bad} passed, {bad} failed")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
