"""Tracking and torque-rate metrics computed from trace columns."""

from __future__ import annotations

import numpy as np


def rmse(reference: np.ndarray, actual: np.ndarray, mask=None) -> np.ndarray:
    """sqrt(mean((reference - actual)^2)) per column over the ticks in ``mask`` (default all)."""
    difference = np.asarray(reference, float) - np.asarray(actual, float)
    if mask is not None:
        difference = difference[mask]
    return np.sqrt(np.mean(difference**2, axis=0))


def max_torque_rate(torque: np.ndarray, rate: float) -> np.ndarray:
    """max over ticks of |tau_k - tau_k-1| * rate [N m/s], per joint (libfranka refuses more
    than 1000 N m/s)."""
    torque = np.asarray(torque, float)
    if len(torque) < 2:
        return np.zeros(torque.shape[1:])
    return np.abs(np.diff(torque, axis=0)).max(axis=0) * rate


def torque_rates(torque: np.ndarray, rate: float) -> np.ndarray:
    """|tau_k - tau_k-1| * rate [N m/s] per tick (from the second) and joint."""
    torque = np.asarray(torque, float)
    return np.abs(np.diff(torque, axis=0)) * rate


def torque_rate_summary(torque: np.ndarray, time: np.ndarray, rate: float, ramp: float,
                        refused_rate: float = 1000.0) -> dict:
    """The torque-rate metrics of a command (docs/theory.md, "The hardware plant"): the maximum
    over the whole run and after the start-up ramp (t >= ``ramp`` [s]), and the 99th percentile
    over the ticks after the ramp, each for the worst joint and per joint [N m/s]; and the ticks
    on which some joint changed faster than ``refused_rate`` (what libfranka refuses), over the
    whole run and after the ramp."""
    rates = torque_rates(torque, rate)
    joints = rates.shape[1] if rates.ndim == 2 else np.shape(torque)[1]
    if len(rates) == 0:
        rates = np.zeros((1, joints))
    after = rates[np.asarray(time, float)[1:len(rates) + 1] >= ramp] if len(time) > 1 else rates[:0]
    if len(after) == 0:
        after = np.zeros((1, joints))
    whole_max, after_max, after_p99 = rates.max(axis=0), after.max(axis=0), np.percentile(after, 99, axis=0)
    refused = rates.max(axis=1) > refused_rate
    return {
        "max_torque_rate_nm_per_s": round(float(whole_max.max()), 1),
        "max_torque_rate_after_ramp_nm_per_s": round(float(after_max.max()), 1),
        "p99_torque_rate_nm_per_s": round(float(after_p99.max()), 1),
        "max_torque_rate_per_joint_nm_per_s": whole_max.round(1).tolist(),
        "max_torque_rate_after_ramp_per_joint_nm_per_s": after_max.round(1).tolist(),
        "p99_torque_rate_per_joint_nm_per_s": after_p99.round(1).tolist(),
        "refused_ticks": int(np.count_nonzero(refused)),
        "refused_ticks_after_ramp": int(np.count_nonzero(after.max(axis=1) > refused_rate)),
    }
