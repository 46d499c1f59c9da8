"""ripples: the wind-blown sand ripple engine in your Python process.

    import ripples
    s = ripples.Sim(model="sca", size=(150, 150), seed=1, delta=12.5)
    s.advance(1_000_000)          # to t = 1e6 iterations
    h = s.heights                 # live read-only numpy view, no copy
    ripples.analyze(h)            # dict: wavelength, density, sigma, kinks, ...
    s.save("run.ckpt"); s2 = ripples.Sim.load("run.ckpt")

Keys are those of `ripples run --help`, with the same defaults, ranges and
messages; a bad key or value raises ValueError with the library's message.
Results are bit for bit those of `ripples run` with the same keys and build.
docs/library.md has the whole interface.
"""
import ctypes

import numpy as np

from . import _lib
from .io import read_results, read_run

__all__ = ["Sim", "analyze", "read_run", "read_results", "RipplesError", "BlowupError",
           "version", "build", "keys"]

_L = _lib.load()


class RipplesError(RuntimeError):
    """A failure of the library that is not a bad value or a file problem."""


class BlowupError(RipplesError):
    """The run blew up (cascade past max_topples, or non-finite heights)."""


def _raise(code, msg):
    msg = msg.decode() if isinstance(msg, bytes) else msg
    if code == _lib.EINVAL:
        raise ValueError(msg)
    if code == _lib.EIO:
        raise OSError(msg)
    if code == _lib.ENOMEM:
        raise MemoryError(msg)
    if code == _lib.EBLOWUP:
        raise BlowupError(msg)
    raise RipplesError(msg)


def version():
    """The library's version string ("0.3.0")."""
    return _L.ripples_version().decode()


def build():
    """The library's build: compiler, flags, commit (checkpoints are per build)."""
    return _L.ripples_build_id().decode()


def keys():
    """Every key of the table, in its order."""
    out, i = [], 0
    while True:
        k = _L.ripples_key_name(i)
        if k is None:
            return out
        out.append(k.decode())
        i += 1


def _text(v):
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e18:
        return str(int(v))
    return str(v)


_INT_MEASURES = {"W", "H", "ripples", "crest_lines", "crest_branches", "kinks", "antikinks"}


def _measures(m):
    out = {}
    for i in range(m.n):
        name, v = m.m[i].name.decode(), m.m[i].value
        out[name] = int(v) if name in _INT_MEASURES and v == v else v
    return out


def analyze(h, prominence=None):
    """The measurements of `ripples analyze` of a 2-D height array h (H, W)
    as a dict: wavelength, density, crests, sigma, relief, kinks, ...
    prominence: least crest prominence (default half the rms roughness)."""
    a = np.asarray(h, dtype=np.float64)
    if a.ndim != 2:
        raise ValueError(f"analyze needs a 2-D array (H, W), got shape {a.shape}")
    if a.strides[1] != 8 or a.strides[0] % 8 or a.strides[0] < 8 * a.shape[1]:
        a = np.ascontiguousarray(a)
    m = _lib.Measures()
    err = ctypes.create_string_buffer(512)
    rc = _L.ripples_analyze(a.ctypes.data, a.shape[1], a.shape[0], a.strides[0] // 8,
                            -1.0 if prominence is None else float(prominence), ctypes.byref(m),
                            err, len(err))
    if rc != 0:
        _raise(rc, err.value)
    return _measures(m)


class _Handle:
    """Owns one C handle and frees it when the last reference goes: the Sim
    and every numpy view of its heights hold one, so that a view never
    outlives the lattice it shows (Sim.close() drops only the Sim's)."""

    def __init__(self, ptr):
        self.ptr = ptr

    def __del__(self):
        if self.ptr and _L is not None:
            _L.ripples_free(self.ptr)
            self.ptr = None


class _Live:
    """The base of a heights view: the array interface and the handle."""

    def __init__(self, handle, iface):
        self._handle = handle
        self.__array_interface__ = iface


class Sim:
    """One simulation.  Sim(model="sca", size=(W, H), seed=1, **keys): every
    other keyword is a key of `ripples run --help` (delta=12.5, scheme="serial",
    iters=2e7, ...).  iters is the run's planned end (default 1e7): advance()
    goes up to it; the coloured scheme's last phase is cut to end there."""

    def __init__(self, model=None, size=None, seed=None, _handle=None, **keys):
        self._hd = None
        if _handle is not None:
            self._hd = _Handle(_handle)
            return
        h = _L.ripples_new()
        if not h:
            raise MemoryError("out of memory")
        self._hd = _Handle(h)
        kv = dict(keys)
        if model is not None:
            kv["model"] = model
        if seed is not None:
            kv["seed"] = seed
        if size is not None:
            W, H = size
            kv["W"], kv["H"] = W, H
        for k, v in kv.items():
            rc = _L.ripples_set(h, k.encode(), _text(v).encode())
            if rc != 0:
                _raise(rc, _L.ripples_error(h))
        rc = _L.ripples_start(h)
        if rc != 0:
            _raise(rc, _L.ripples_error(h))

    @classmethod
    def load(cls, path, **overrides):
        """The simulation saved in checkpoint `path` (by save() or `ripples run`);
        overrides may change iters, threads, max_topples and output keys."""
        ini = "".join(f"{k} = {_text(v)}\n" for k, v in overrides.items())
        err = ctypes.create_string_buffer(4096)
        code = ctypes.c_int(0)
        h = _L.ripples_load(str(path).encode(), ini.encode(), ctypes.byref(code), err, len(err))
        if not h:
            _raise(code.value, err.value)
        return cls(_handle=h)

    @property
    def _h(self):
        return self._hd.ptr if self._hd is not None else None

    def _check(self):
        if not self._h:
            raise RipplesError("this Sim was closed")
        return self._h

    def advance(self, t, progress=None):
        """Runs to iteration t (at most iters; the coloured and sync schemes may
        pass t by less than a phase).  progress(t, target) is called about every
        0.1 s; a true return value stops early.  Ctrl-C stops at the next call
        and raises KeyboardInterrupt with the state whole.  Returns the time."""
        h = self._check()
        caught = []

        def cb(now, target, _user):
            try:
                return 1 if progress is not None and progress(now, target) else 0
            except BaseException as e:  # KeyboardInterrupt too: stop, re-raise below
                caught.append(e)
                return 1

        fn = _lib.PROGRESS(cb)
        rc = _L.ripples_advance(h, int(t), fn, None)
        if caught:
            raise caught[0]
        if rc < 0:
            _raise(rc, _L.ripples_error(h))
        return self.t

    @property
    def t(self):
        """Iterations done."""
        return _L.ripples_time(self._check())

    @property
    def checksum(self):
        """The checksum `ripples run` prints, as 16 hex digits."""
        return f"{_L.ripples_checksum(self._check()):016x}"

    def get(self, key):
        """Key `key`'s value as text (resolved: threads, bands, ... filled in)."""
        buf = ctypes.create_string_buffer(2048)
        if _L.ripples_get(self._check(), key.encode(), buf, len(buf)) != 0:
            raise ValueError(f"unknown key '{key}' (ripples.keys() lists them)")
        return buf.value.decode()

    @property
    def heights(self):
        """The live heights, a read-only numpy view (H, W) of the lattice
        itself (no copy; rows are padded, so it is not C-contiguous).  It
        shows the lattice as it is: after advance() the same view has the new
        heights."""
        v = _lib.View()
        rc = _L.ripples_heights(self._check(), ctypes.byref(v))
        if rc != 0:
            _raise(rc, _L.ripples_error(self._h))
        typestr = "<f8" if v.elem_size == 8 else "<f4"
        iface = {"shape": (v.H, v.W), "strides": (v.stride * v.elem_size, v.elem_size),
                 "typestr": typestr, "data": (v.data, True), "version": 3}
        return np.asarray(_Live(self._hd, iface))

    def heights_copy(self):
        """A copy of the heights as a C-contiguous float64 array (H, W)."""
        W, H = int(self.get("W")), int(self.get("H"))
        out = np.empty((H, W), dtype=np.float64)
        rc = _L.ripples_copy_heights(self._check(), out.ctypes.data)
        if rc != 0:
            _raise(rc, _L.ripples_error(self._h))
        return out

    def analyze(self, prominence=None):
        """ripples.analyze of the live lattice."""
        m = _lib.Measures()
        rc = _L.ripples_observe(self._check(), -1.0 if prominence is None else float(prominence),
                                ctypes.byref(m))
        if rc != 0:
            _raise(rc, _L.ripples_error(self._h))
        return _measures(m)

    def stats(self):
        """The whole-lattice measures of series.csv's rows on the live heights:
        a dict of hmax, hmin, relief, mean, mass, rough and finite (bool)."""
        st = _lib.Stats()
        rc = _L.ripples_lattice_stats(self._check(), ctypes.byref(st))
        if rc != 0:
            _raise(rc, _L.ripples_error(self._h))
        d = {name: getattr(st, name) for name, _ in st._fields_}
        d["finite"] = bool(d["finite"])
        return d

    def counters(self):
        """The counters a run accumulates (ripples_counters; summary.ini's
        topples, quiet_iterations, ... of `ripples run`): a dict of ints and
        floats, the avalanche histograms `size` and `sand` as lists, and
        `unstable` and `blown` as bools."""
        c = _lib.Counts()
        rc = _L.ripples_counters(self._check(), ctypes.byref(c))
        if rc != 0:
            _raise(rc, _L.ripples_error(self._h))
        d = {}
        for name, _ in c._fields_:
            v = getattr(c, name)
            d[name] = list(v) if name in ("size", "sand") else v
        d["unstable"], d["blown"] = bool(d["unstable"]), bool(d["blown"])
        return d

    def geometry(self):
        """The coloured scheme's bands (ripples_geometry: the keys resolved as
        the start resolves them): a dict of bands, margin (rows) and
        phase_len (iterations per band per phase), and lanes, the SIMD lanes
        key simd resolves to on this CPU (ripples_simd_lanes: 1, 4 or 8).
        Raises ValueError for another scheme."""
        nb, m, pl = ctypes.c_int(), ctypes.c_int(), ctypes.c_uint64()
        rc = _L.ripples_geometry(self._check(), ctypes.byref(nb), ctypes.byref(m), ctypes.byref(pl))
        if rc != 0:
            _raise(rc, "the coloured scheme's geometry: the scheme is not coloured, or H is too small")
        lanes = _L.ripples_simd_lanes(self._h)
        if lanes < 0:
            _raise(lanes, _L.ripples_error(self._h))
        return {"bands": nb.value, "margin": m.value, "phase_len": pl.value, "lanes": lanes}

    def save(self, path):
        """Writes a checkpoint of the whole state to `path` (atomically)."""
        rc = _L.ripples_save(self._check(), str(path).encode())
        if rc != 0:
            _raise(rc, _L.ripples_error(self._h))

    def close(self):
        """Ends this Sim: later calls raise RipplesError.  The lattice is freed
        at once, or when the last numpy view of its heights goes."""
        self._hd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        if not self._h:
            return "<ripples.Sim closed>"
        return (f"<ripples.Sim {self.get('model')} {self.get('W')}x{self.get('H')} "
                f"seed {self.get('seed')} t={self.t}>")
