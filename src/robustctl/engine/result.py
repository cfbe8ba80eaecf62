"""Typed simulation results with documented axis order and a per-sample status."""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np


class Status(IntEnum):
    """Outcome of one sample. The value is stored per sample in :attr:`SimResult.status`."""

    OK = 0
    DIVERGED = 1
    NONFINITE = 2

    @property
    def message(self) -> str:
        return {0: "ok", 1: "diverged: a state exceeded the divergence limit",
                2: "non-finite: a state or control became NaN or infinite"}[int(self)]


@dataclass(frozen=True, eq=False)
class SimResult:
    """Closed-loop trajectories of N samples.

    Axis order everywhere is (sample, time, channel). Records are taken every
    ``record_every`` control periods at ``t``; ``x`` is the plant state at ``t``, ``u`` the
    (limited) command held over [t, t + Ts), ``v`` the plant input produced by the
    actuator from ``u``, ``r`` the reference, ``z`` the controller state after the tick.
    After a failure a sample's remaining records are NaN.
    """

    t: np.ndarray                  # (nt,)
    x: np.ndarray                  # (N, nt, nx)
    u: np.ndarray                  # (N, nt, nu)
    v: np.ndarray                  # (N, nt, nu)
    r: np.ndarray                  # (N, nt, nr)
    z: np.ndarray                  # (N, nt, nz)
    status: np.ndarray             # (N,) int8, values of Status
    t_fail: np.ndarray             # (N,) time of failure, NaN where ok
    u_peak: np.ndarray             # (N, nu) max abs(command before limits) over every period
    seeds: np.ndarray              # (N,) uint64 noise seed of each sample
    root_seed: int | None
    Ts: float
    substeps: int
    method: str
    state_names: tuple
    input_names: tuple
    controller_state_names: tuple
    info: dict = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        return self.x.shape[0]

    @property
    def ok(self) -> np.ndarray:
        return self.status == Status.OK

    def messages(self) -> list[str]:
        out = []
        for s, tf in zip(self.status, self.t_fail):
            st = Status(int(s))
            out.append(st.message if st == Status.OK else f"{st.message} at t = {tf:.6g} s")
        return out

    @property
    def dt(self) -> float:
        """Spacing of the records."""
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else self.Ts

    def error(self) -> np.ndarray:
        """x - r over the channels the reference covers, (N, nt, nr)."""
        nr = self.r.shape[2]
        return self.x[:, :, :nr] - self.r

    def state(self, name: str) -> np.ndarray:
        from .._validate import choice
        return self.x[:, :, self.state_names.index(choice("state", name, self.state_names))]

    def sample(self, i: int) -> "SimResult":
        """Sample ``i`` as a batch of one."""
        sl = slice(i, i + 1)
        return SimResult(self.t, self.x[sl], self.u[sl], self.v[sl], self.r[sl], self.z[sl], self.status[sl],
                         self.t_fail[sl], self.u_peak[sl], self.seeds[sl], self.root_seed, self.Ts, self.substeps,
                         self.method, self.state_names, self.input_names, self.controller_state_names, self.info)

    def to_dataframe(self):
        """Long table: one row per (sample, t), columns sample, t, states, inputs, references, controller states."""
        import pandas as pd
        N, nt = self.x.shape[:2]
        cols = {"sample": np.repeat(np.arange(N), nt), "t": np.tile(self.t, N)}
        for arr, names, prefix in ((self.x, self.state_names, ""), (self.u, self.input_names, ""),
                                   (self.v, self.input_names, "plant_"),
                                   (self.r, self._ref_names(), "ref_"),
                                   (self.z, self.controller_state_names, "ctrl_")):
            for j, nm in enumerate(names):
                cols[prefix + nm] = arr[:, :, j].ravel()
        return pd.DataFrame(cols)

    def _ref_names(self):
        nr = self.r.shape[2]
        return list(self.state_names[:nr]) if nr <= len(self.state_names) else [f"r{j}" for j in range(nr)]
