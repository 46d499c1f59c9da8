"""Readers of what `ripples run` and `ripples sweep` write, into numpy arrays
(or pandas DataFrames when pandas is installed and asked for; never required).
"""
import configparser
import os

import numpy as np


def _ini(path):
    """An INI file of ripples (params.ini, summary.ini: one [section] header,
    then "name = value") as a dict of text values."""
    cp = configparser.ConfigParser(interpolation=None, inline_comment_prefixes=None)
    cp.optionxform = str  # keys are case-sensitive (W, H, D)
    with open(path) as f:
        text = f.read()
    if not text.lstrip().startswith("["):  # a file written before the header
        text = "[ripples]\n" + text
    cp.read_string(text)
    out = {}
    for sec in cp.sections():
        out.update(cp[sec])
    return out


def _number(v):
    try:
        f = float(v)
    except ValueError:
        return v
    return int(f) if f.is_integer() and "." not in v and "e" not in v.lower() else f


def _csv(path, pandas):
    if pandas is None:
        try:
            import pandas as pd  # noqa: F401
            pandas = True
        except ImportError:
            pandas = False
    if pandas:
        import pandas as pd
        return pd.read_csv(path)
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


def read_results(path, pandas=None):
    """A sweep's results.csv (or the sweep folder holding it): a numpy
    structured array with one field per column, or a pandas DataFrame when
    pandas is installed (pandas=None) or asked for (pandas=True)."""
    if os.path.isdir(path):
        path = os.path.join(path, "results.csv")
    return _csv(path, pandas)


def read_run(folder, pandas=None, mmap=True):
    """A run folder as a dict: params and summary (dicts, numbers converted),
    series and observables (structured arrays or DataFrames), final (the
    heights, H x W), snapshots (K x H x W, memory-mapped) and snapshot_t, each
    present when the run wrote it.  Reads the folder of an unfinished run
    (DIR.part) too: its .part files and last.npy."""
    out = {}
    def find(name):
        for n in (name, name + ".part"):
            p = os.path.join(folder, n)
            if os.path.exists(p):
                return p
        return None
    for key, name in (("params", "params.ini"), ("summary", "summary.ini")):
        p = find(name)
        if p:
            out[key] = {k: _number(v) for k, v in _ini(p).items()}
    for key, name in (("series", "series.csv"), ("observables", "observables.csv")):
        p = find(name)
        if p:
            out[key] = _csv(p, pandas)
    for name in ("final.npy", "last.npy"):
        p = find(name)
        if p:
            out["final"] = np.load(p)
            break
    p = find("snapshots.npy")
    if p:
        out["snapshots"] = np.load(p, mmap_mode="r" if mmap else None)
        t = find("snapshots.csv")
        if t:
            out["snapshot_t"] = np.loadtxt(t, delimiter=",", skiprows=1, dtype=np.uint64,
                                           ndmin=2)[:, 1]
    return out
