"""icocal: calibrate wearable accelerometers, read their recordings (docs/python.md).

The same engine and vocabulary as the ``icocal`` command line: every dict has the keys of the
matching ``--json`` output, every option is named after the command's flag, and every error is
an :class:`Error` carrying the message the command line prints.

    >>> import icocal
    >>> data, info = icocal.read("week.cwa")        # NumPy arrays t, x, y, z, temperature, flags
    >>> info["rate_hz"], info["samples"]
    >>> cal = icocal.autocal(data)                  # free-living autocalibration
    >>> calibrated = icocal.apply(cal, data)

The work is done in C++ without the GIL, so threads reading or fitting different files run in
parallel.
"""

import os as _os

from . import _native
from ._native import DesignError, Error, FileError, FormatError

__version__ = _native.__version__

__all__ = [
    "Error",
    "FileError",
    "FormatError",
    "DesignError",
    "read",
    "inspect",
    "design",
    "calibrate",
    "autocal",
    "apply",
    "read_calibration",
    "write_calibration",
]


def read(path, as_frame=False, *, rate=None, time_unit="auto", progress=None):
    """Reads a recording of any format icocal reads (.cwa, .gt3x, GENEActiv .bin, CSV/text).

    Returns ``(data, info)``: ``data`` a dict of NumPy arrays ``t`` (s, float64; Unix time when
    the file has it), ``x``, ``y``, ``z`` (g, float64), ``temperature`` (°C, float32, NaN when
    unknown) and ``flags`` (uint32: 1 saturated, 2 after a gap); ``info`` the keys of
    ``icocal inspect --json``. With ``as_frame=True``, ``data`` is a pandas DataFrame indexed
    by time (UTC ``datetime64[ns]`` when the file's clock is Unix time, else seconds).

    ``rate`` (Hz) and ``time_unit`` (s, ms, us, ns) are ``--rate`` and ``--time-unit`` for text
    files. ``progress(fraction)`` is called now and then; returning False cancels.
    """
    data, info = _native.read(
        _os.fspath(path), float("nan") if rate is None else float(rate), time_unit, progress
    )
    if as_frame:
        data = _frame(data, info)
    return data, info


def _frame(data, info):
    import pandas as pd  # optional: only as_frame needs it

    t = data["t"]
    if info.get("start") is not None:
        index = pd.to_datetime(t, unit="s", utc=True)
    else:
        index = pd.Index(t)
    index.name = "time"
    columns = {k: data[k] for k in ("x", "y", "z", "temperature", "flags")}
    return pd.DataFrame(columns, index=index, copy=False)


def inspect(path):
    """What a recording holds: the keys of ``icocal inspect --json`` (format, device, serial,
    rate_hz, measured_rate_hz, range_g, start, end, samples, gaps, damaged_blocks,
    temperature_c)."""
    return _native.inspect(_os.fspath(path))


def design():
    """The icosahedron design: the keys of ``icocal design --json`` (targets, tilt_deg,
    moment_inverse, det_moment, max_prediction_variance, g_efficiency, d_efficiency)."""
    return _native.design()


def _data(path_or_data):
    """A path as str; a pandas DataFrame (as read(as_frame=True) gives) as a dict of arrays."""
    if isinstance(path_or_data, (str, bytes)) or hasattr(path_or_data, "__fspath__"):
        return _os.fspath(path_or_data)
    if hasattr(path_or_data, "columns") and hasattr(path_or_data, "index"):
        frame = path_or_data
        data = {k: frame[k].to_numpy() for k in frame.columns}
        if "t" not in data:
            index = frame.index
            if hasattr(index, "tz"):  # a DatetimeIndex: Unix seconds
                data["t"] = index.as_unit("ns").asi8 / 1e9 if hasattr(index, "as_unit") \
                    else index.asi8 / 1e9
            else:
                data["t"] = index.to_numpy(dtype=float)
        return data
    return path_or_data


def _is_result(calibration):
    """An autocal/calibrate result (its calibration under "calibration"), not a file's dict."""
    return (isinstance(calibration, dict) and "calibration" in calibration
            and calibration.get("format") != "icocal-calibration")


def _nan(value):
    return float("nan") if value is None else float(value)


def autocal(path_or_data, *, temperature="auto", epoch=10.0, max_sd=13.0, model="auto",
            gravity=None, scale=1.0, zero=0.0, range=None, progress=None):
    """Free-living autocalibration (``icocal autocal``, docs/autocal.md) of a recording (a path)
    or of data (read's dict, or its DataFrame).

    Options are the command's flags: ``temperature`` auto|on|off, ``epoch`` (s), ``max_sd``
    (mg), ``model`` auto|symmetric-9|offset-scale-6, ``gravity`` (m/s²), ``scale`` and ``zero``
    (text recordings in counts), ``range`` (g). Returns the dict of ``icocal autocal --json``
    and ``calibration``: the calibration file ``--out`` would write (None without a fit; marked
    failed when the verdict failed), for :func:`apply` and :func:`write_calibration`.
    """
    zero = [float(z) for z in zero] if hasattr(zero, "__len__") else [float(zero)]
    return _native.autocal(_data(path_or_data), temperature, float(epoch), float(max_sd), model,
                           _nan(gravity), float(scale), zero,
                           float("inf") if range is None else float(range), progress)


def calibrate(path_or_data, *, scale=None, zero=None, range=None, rate=None, time_unit="auto",
              hold=1.0, window=0.5, max_sd=13.0, method="geometric", cal=None, prior=None,
              model="auto", gravity=None, latitude=None, altitude=0.0, pose_error=None):
    """Calibrates from the still windows of a desk recording (``icocal calibrate``): a path, or
    data (read's dict or DataFrame, x, y, z in g).

    Options are the command's flags: ``scale`` (units per g), ``zero``, ``range`` (g), ``rate``
    (Hz) and ``time_unit`` for text files; ``hold``, ``window`` (s) and ``max_sd`` (mg) of the
    still windows; ``method`` geometric|closed|recursive; ``cal`` the calibration in use (a
    path, or "auto"); ``prior`` a free-living result or recording; ``model``, ``gravity``
    (m/s²), ``latitude`` (°) with ``altitude`` (m), ``pose_error`` (mg). Returns the dict of
    ``icocal calibrate --json`` and ``calibration``, the file ``--out`` would write. Raises
    DesignError when the poses cannot identify the model (the message says which parameters),
    ValueError for a bad option, FileError/FormatError for a file.
    """
    if zero is None:
        zero = []
    elif hasattr(zero, "__len__"):
        zero = [float(z) for z in zero]
    else:
        zero = [float(zero)]
    return _native.calibrate(
        _data(path_or_data), _nan(scale), zero, _nan(range), _nan(rate), time_unit, float(hold),
        float(window), float(max_sd), method, "" if cal is None else _os.fspath(cal),
        "" if prior is None else _os.fspath(prior), model, _nan(gravity), _nan(latitude),
        float(altitude), _nan(pose_error))


def apply(calibration, data, *, temperature=None, allow_failed=False):
    """Calibrates data (read's dict or DataFrame, x, y, z in g) with a calibration: a path to a
    ``*.icocal.json`` file, or the dict read_calibration, autocal or calibrate give (their
    ``calibration``). A = S (V + O), or S (V + O + K (T − T0)) with a temperature term, as
    ``icocal apply`` computes it. ``temperature`` (°C) is used for samples without one; a file
    marked failed is refused unless ``allow_failed``. Returns a dict like data's with x, y, z
    calibrated (the same type back when data is a DataFrame)."""
    if _is_result(calibration):
        calibration = calibration["calibration"]
        if calibration is None:
            raise Error("calibration: the result has no fit, so there is nothing to apply")
    arrays = _data(data)
    out = _native.apply(calibration, arrays, _nan(temperature), bool(allow_failed))
    if hasattr(data, "columns") and hasattr(data, "index"):
        frame = data.copy()
        for k in ("x", "y", "z"):
            frame[k] = out[k]
        return frame
    return out


def read_calibration(path):
    """Reads and checks a calibration file (``*.icocal.json``) as ``icocal info`` does; the
    dict has the file's keys (docs/calibration-file.md)."""
    return _native.read_calibration(_os.fspath(path))


def write_calibration(calibration, path):
    """Writes a calibration (the dict read_calibration, autocal or calibrate give) to path,
    checked as the reader checks it, replacing the file whole or not at all."""
    if _is_result(calibration):
        calibration = calibration["calibration"]
        if calibration is None:
            raise Error("calibration: the result has no fit, so there is nothing to write")
    _native.write_calibration(calibration, _os.fspath(path))
