"""ctypes declarations of libripples (include/ripples.h) and where to find it.

The library is looked for, in order: the path in $RIPPLES_LIB; the build tree
this package sits in (python/ripples -> build/libripples.so); the lib folder of
an installed tree (PREFIX/lib/python3/dist-packages/ripples -> PREFIX/lib);
then the system's search (LD_LIBRARY_PATH, ldconfig).
"""
import ctypes
import ctypes.util
import os

API_VERSION = 1

OK, STOPPED, EINVAL, ESTATE, ENOMEM, EIO, EBLOWUP = 0, 1, -1, -2, -3, -4, -5

MEASURES_MAX = 40


class View(ctypes.Structure):
    _fields_ = [("data", ctypes.c_void_p), ("W", ctypes.c_int), ("H", ctypes.c_int),
                ("stride", ctypes.c_ssize_t), ("elem_size", ctypes.c_int)]


class Measure(ctypes.Structure):
    _fields_ = [("name", ctypes.c_char * 24), ("value", ctypes.c_double)]


class Measures(ctypes.Structure):
    _fields_ = [("n", ctypes.c_int), ("m", Measure * MEASURES_MAX)]


AVAL_BINS = 40  # RIPPLES_AVAL_BINS


class Stats(ctypes.Structure):
    """ripples_stats."""
    _fields_ = [("hmax", ctypes.c_double), ("hmin", ctypes.c_double),
                ("relief", ctypes.c_double), ("mean", ctypes.c_double),
                ("mass", ctypes.c_double), ("rough", ctypes.c_double),
                ("finite", ctypes.c_int)]


class Counts(ctypes.Structure):
    """ripples_counts."""
    _fields_ = [("t", ctypes.c_uint64), ("topples", ctypes.c_uint64),
                ("relax_topples", ctypes.c_uint64), ("deferred", ctypes.c_uint64),
                ("phase", ctypes.c_uint64), ("unstable", ctypes.c_int), ("blown", ctypes.c_int),
                ("quiet", ctypes.c_uint64), ("cascades", ctypes.c_uint64),
                ("sum_size", ctypes.c_uint64), ("max_size", ctypes.c_uint64),
                ("sum_sand", ctypes.c_double),
                ("size", ctypes.c_uint64 * AVAL_BINS), ("sand", ctypes.c_uint64 * AVAL_BINS)]


PROGRESS = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_uint64, ctypes.c_uint64, ctypes.c_void_p)


def _candidates():
    env = os.environ.get("RIPPLES_LIB")
    if env:
        yield env
    here = os.path.dirname(os.path.abspath(__file__))
    yield os.path.join(here, "..", "..", "build", "libripples.so")
    yield os.path.join(here, "..", "..", "..", "libripples.so.0")
    found = ctypes.util.find_library("ripples")
    if found:
        yield found
    yield "libripples.so.0"


def load():
    """The loaded library with every API function declared; OSError if none."""
    tried = []
    for path in _candidates():
        if os.path.sep in path and not os.path.exists(path):
            tried.append(path)
            continue
        try:
            lib = ctypes.CDLL(path)
        except OSError as e:
            tried.append(f"{path} ({e})")
            continue
        _declare(lib)
        if lib.ripples_api_version() != API_VERSION:
            raise OSError(f"{path} has API version {lib.ripples_api_version()}, "
                          f"this module needs {API_VERSION}")
        return lib
    raise OSError("libripples not found; build it (make lib) or set RIPPLES_LIB to its path. "
                  "Tried: " + "; ".join(tried))


def _declare(lib):
    P, S, I, U64 = ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_uint64
    SZ = ctypes.c_size_t
    sigs = {
        "ripples_api_version": (I, []),
        "ripples_version": (S, []),
        "ripples_build_id": (S, []),
        "ripples_key_name": (S, [I]),
        "ripples_new": (P, []),
        "ripples_set": (I, [P, S, S]),
        "ripples_set_ini": (I, [P, S]),
        "ripples_get": (I, [P, S, ctypes.c_char_p, SZ]),
        "ripples_start": (I, [P]),
        "ripples_advance": (I, [P, U64, PROGRESS, P]),
        "ripples_time": (U64, [P]),
        "ripples_checksum": (U64, [P]),
        "ripples_heights": (I, [P, ctypes.POINTER(View)]),
        "ripples_copy_heights": (I, [P, ctypes.c_void_p]),
        "ripples_observe": (I, [P, ctypes.c_double, ctypes.POINTER(Measures)]),
        "ripples_analyze": (I, [ctypes.c_void_p, I, I, ctypes.c_ssize_t, ctypes.c_double,
                                ctypes.POINTER(Measures), ctypes.c_char_p, SZ]),
        "ripples_save": (I, [P, S]),
        "ripples_load": (P, [S, S, ctypes.POINTER(I), ctypes.c_char_p, SZ]),
        "ripples_error": (S, [P]),
        "ripples_lattice_stats": (I, [P, ctypes.POINTER(Stats)]),
        "ripples_counters": (I, [P, ctypes.POINTER(Counts)]),
        "ripples_geometry": (I, [P, ctypes.POINTER(I), ctypes.POINTER(I), ctypes.POINTER(U64)]),
        "ripples_simd_lanes": (I, [P]),
        "ripples_free": (None, [P]),
    }
    for name, (res, args) in sigs.items():
        f = getattr(lib, name)
        f.restype = res
        f.argtypes = args
