"""Group stamped sensor samples into lockstep ticks (ROS-free; used by the nav nodes and the replay
evaluation, so both hand the Navigator exactly the same :class:`~vtvl_nav.interface.Tick` objects).

Tick k (time t_k) holds the IMU, barometer and rangefinder samples stamped in (t_{k-1}, t_k] and the GNSS fixes
*published* in that window (measurement instant + latency). The sample instants are known in advance from
the rates (:func:`vtvl_common.timing.sample_times`, the same grid the plant samples on), so a tick is
complete exactly when every expected sample has arrived — no waiting on wall time in the normal case.
A tick that cannot complete (a dropped sample, a dead sensor) is released by :meth:`TickAssembler.force`
after the node's timeout with whatever arrived.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vtvl_common.timing import sample_times
from vtvl_nav.config import NavConfig
from vtvl_nav.interface import BaroSample, GnssSample, ImuSample, RangeSample, Tick

__all__ = ["TickAssembler"]

NS = 1_000_000_000


@dataclass
class _Pending:
    t_ns: int
    want_imu: set[int]
    want_baro: set[int]
    want_gnss: set[int]
    want_range: set[int]
    tick: Tick = field(default_factory=lambda: Tick(0.0))


class TickAssembler:
    """Collects samples; :meth:`ready` returns the ticks that are complete, in order.

    Parameters
    ----------
    cfg : NavConfig
        Rates, GNSS latency and the tick length.
    """

    def __init__(self, cfg: NavConfig):
        self.cfg = cfg
        self.tick_ns = round(cfg.lockstep.tick_s * NS)
        self._pending: dict[int, _Pending] = {}
        self._next_k = 0  # index of the next tick to release
        self._early: list[tuple[str, int, object]] = []  # samples of ticks not announced yet
        self._end_ns: int | None = None  # the flight ended here: no samples after it will come
        self.lost: set[str] = set()  # sensor kinds not awaited (silent in a forced tick) until they send again

    # -- which samples belong to a tick -----------------------------------------------------------------
    def _expected(self, k: int) -> tuple[set[int], set[int], set[int], set[int]]:
        t0, t1 = (k - 1) * self.cfg.lockstep.tick_s, k * self.cfg.lockstep.tick_s
        if k == 0:
            return set(), set(), set(), set()
        imu = {round(t * NS) for t in sample_times(t0, t1, self.cfg.imu.rate_hz)}
        baro = {round(t * NS) for t in sample_times(t0, t1, self.cfg.baro.rate_hz)}
        gnss: set[int] = set()
        if self.cfg.gnss.enabled:
            lat = self.cfg.gnss.latency_s
            g = sample_times(t0 - lat, t1 - lat, self.cfg.gnss.rate_hz)
            gnss = {round(t * NS) for t in g if t > 0.0}
        rng: set[int] = set()
        if self.cfg.range.enabled:
            rng = {round(t * NS) for t in sample_times(t0, t1, self.cfg.range.rate_hz)}
        if self._end_ns is not None:
            imu, baro = {t for t in imu if t <= self._end_ns}, {t for t in baro if t <= self._end_ns}
            gnss = {t for t in gnss if t <= self._end_ns}
            rng = {t for t in rng if t <= self._end_ns}
        return imu, baro, gnss, rng

    def end_at(self, t_ns: int) -> None:
        """The flight ended at ``t_ns`` (``flight_end`` event): samples after it will not come. (At the
        end of a tick — rest, timeout — the sample at the end instant is delivered; an airframe strike located
        exactly on a sample instant — measure zero — would cost one forced tick.)"""
        self._end_ns = t_ns
        for p in self._pending.values():
            for want in (p.want_imu, p.want_baro, p.want_gnss, p.want_range):
                want.difference_update({t for t in want if t > t_ns})

    def tick_of(self, kind: str, t_ns: int) -> int:
        """Index of the tick a sample belongs to (GNSS by its publication time)."""
        if kind == "gnss":
            t_ns += round(self.cfg.gnss.latency_s * NS)
        return max(0, -(-t_ns // self.tick_ns))  # ceil: (t_{k-1}, t_k] -> k

    def announce(self, t_ns: int) -> None:
        """The sim's /clock(t_k): tick k exists (all ticks up to it are expected, in order)."""
        k = t_ns // self.tick_ns
        for j in range(self._next_k, k + 1):
            if j not in self._pending:
                imu, baro, gnss, rng = self._expected(j)
                self._pending[j] = _Pending(j * self.tick_ns, imu, baro, gnss, rng, Tick(j * self.tick_ns / NS))
        early, self._early = self._early, []
        for kind, ts, sample in early:
            self._add(kind, ts, sample)

    def add_imu(self, t_ns: int, gyro: np.ndarray, accel: np.ndarray) -> None:
        self._add("imu", t_ns, ImuSample(t_ns / NS, gyro, accel))

    def add_baro(self, t_ns: int, pressure_pa: float) -> None:
        self._add("baro", t_ns, BaroSample(t_ns / NS, pressure_pa))

    def add_gnss(self, t_ns: int, sample: GnssSample) -> None:
        self._add("gnss", t_ns, sample)

    def add_range(self, t_ns: int, range_m: float) -> None:
        self._add("range", t_ns, RangeSample(t_ns / NS, range_m))

    def _add(self, kind: str, t_ns: int, sample: object) -> None:
        self.lost.discard(kind)  # it is back
        k = self.tick_of(kind, t_ns)
        if k < self._next_k:
            return  # its tick was already released (forced): too late, dropped
        p = self._pending.get(k)
        if p is None:
            self._early.append((kind, t_ns, sample))
            return
        want = self._wants(p)[kind]
        want.discard(t_ns)
        getattr(p.tick, kind).append(sample)

    @staticmethod
    def _wants(p: _Pending) -> dict[str, set[int]]:
        return {"imu": p.want_imu, "baro": p.want_baro, "gnss": p.want_gnss, "range": p.want_range}

    def _complete(self, p: _Pending) -> bool:
        want = self._wants(p)
        return not any(w for kind, w in want.items() if kind not in self.lost)

    def ready(self) -> list[Tick]:
        """Complete ticks in order (each released once), samples sorted by stamp."""
        out = []
        while self._next_k in self._pending and self._complete(self._pending[self._next_k]):
            out.append(self._release())
        return out

    def waiting_for(self) -> tuple[int, dict[str, int]] | None:
        """The oldest unreleased tick's stamp and how many samples of each kind it still misses."""
        p = self._pending.get(self._next_k)
        if p is None or self._complete(p):
            return None
        return p.t_ns, {kind: len(w) for kind, w in self._wants(p).items()}

    def force(self) -> Tick | None:
        """Release the oldest announced tick as it is (after a timeout). A sensor kind of which the tick
        expected samples but got none is marked lost: later ticks do not wait for it (a dead sensor costs
        one timeout, not one per tick) until a sample of that kind arrives again."""
        p = self._pending.get(self._next_k)
        if p is None:
            return None
        got = {"imu": p.tick.imu, "baro": p.tick.baro, "gnss": p.tick.gnss, "range": p.tick.range}
        want = self._wants(p)
        self.lost.update(kind for kind in want if want[kind] and not got[kind])
        return self._release()

    def _release(self) -> Tick:
        p = self._pending.pop(self._next_k)
        self._next_k += 1
        t = p.tick
        t.imu.sort(key=lambda s: s.t_s)
        t.baro.sort(key=lambda s: s.t_s)
        t.gnss.sort(key=lambda s: s.t_s)
        t.range.sort(key=lambda s: s.t_s)
        return t
