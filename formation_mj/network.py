"""The communication layer: who sends what to whom and when, and what it costs, for R runs at once.

Laws use it rather than write it: a ``Network`` carries broadcasts along the edges of a directed
graph (optionally losing or delaying them) and counts every transmission; ``Events`` logs every
control computation (event) of every robot and gives the inter-event times and the Zeno check (a
law's own schedule decides when a robot computes and when it sends: seed 000's periodic, event-
and self-triggered schedules are its kernel's). Time is counted in samples k of the sampling
period h.

Every array has a leading run axis (R runs of one team, the batch): one run's network is built,
configured and then joined with the others by ``Network.stack``; each run keeps its own generator,
faults and counts, and every operation is elementwise or within one run, so a run's bits do not
depend on the batch it is in.
"""

import functools
import math
import time
from collections.abc import Sequence

import numpy as np


class Network:
    """Broadcasts over a directed graph, with optional packet loss and delay, links that drop out
    and robots that fall silent (a scenario's ``[faults]``, :meth:`configure`), for R runs.

    Args:
        listens: (N, N) boolean, ``listens[i, j]`` when robot i receives what robot j sends.
        rng: generator for packet loss (the seed tree's ``network`` stream).
        loss: probability that one message on one link is lost.
        delay: samples between a send and its delivery.

    A network is built for one run (R = 1); :meth:`stack` joins runs. Values are (R, N) or
    (R, N, d): one number or one vector per sender. ``wall_s`` sums the wall time spent in it (the
    runner reports it apart from the law's).
    """

    def __init__(
        self, listens: np.ndarray, rng: np.random.Generator, loss: float = 0.0, delay: int = 0
    ) -> None:
        self.listens = np.asarray(listens, dtype=bool)[None]  # (R, N, N)
        self.rngs = [rng]
        self.loss = np.array([float(loss)])  # (R,)
        self.delay = np.array([int(delay)])  # (R,)
        self._reset_counts()
        self.wall_s = 0.0
        # (first due sample, due sample per run or -1, links, values): a run's message is
        # delivered once, in sending order
        self._pending: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
        self._down: list[
            tuple[int, int, int, int, int]
        ] = []  # (run, i, j, first, last): i hears no j
        self._silent: list[
            tuple[int, int, int, int]
        ] = []  # (run, robot, first, last): sends nothing

    def _reset_counts(self) -> None:
        r, n = self.listens.shape[:2]
        self.inbox = np.full((r, n, n), np.nan)  # inbox[r, i, j]: latest value i has from j
        self.transmissions = np.zeros((r, n), dtype=int)  # broadcasts sent, per sender
        self.delivered = np.zeros((r, n), dtype=int)  # messages received, per receiver
        self.lost = np.zeros((r, n), dtype=int)  # messages lost, per receiver
        self.cut = np.zeros((r, n), dtype=int)  # messages on a link that was down, per receiver

    @classmethod
    def stack(cls, nets: Sequence["Network"]) -> "Network":
        """One network of the runs of ``nets`` (each configured, none used yet), in their order."""
        net = cls.__new__(cls)
        net.listens = np.concatenate([n.listens for n in nets])
        net.rngs = [g for n in nets for g in n.rngs]
        net.loss = np.concatenate([n.loss for n in nets])
        net.delay = np.concatenate([n.delay for n in nets])
        net._reset_counts()
        net.wall_s, net._pending = 0.0, []
        offsets = np.cumsum([0] + [len(n.rngs) for n in nets])
        net._down = [(r + o, *f) for n, o in zip(nets, offsets, strict=False) for r, *f in n._down]
        net._silent = [
            (r + o, *f) for n, o in zip(nets, offsets, strict=False) for r, *f in n._silent
        ]
        return net

    def configure(self, faults, period: float) -> None:
        """Apply a scenario's ``[faults]`` (``schema.Faults``) to every run at the sampling period
        [s]: its loss and delay, its links down and its silent robots over their windows (in
        samples k with start <= k h < end)."""
        runs = len(self.rngs)
        self.loss = np.full(runs, float(faults.loss))
        self.delay = np.full(runs, int(faults.delay))

        def window(start: float, end: float) -> tuple[int, int]:
            last = math.ceil(end / period - 1e-9) - 1 if math.isfinite(end) else 2**62
            return math.ceil(start / period - 1e-9), last

        self._down = [
            (r, f.to - 1, f.source - 1, *window(f.start, f.end))
            for r in range(runs)
            for f in faults.links
        ]
        self._silent = [
            (r, f.robot - 1, *window(f.start, f.end))
            for r in range(runs)
            for f in faults.robots
            if f.fault == "silent"
        ]

    def broadcast(self, k: int, senders: np.ndarray, values: np.ndarray) -> None:
        """Robots where ``senders`` (R, N) is true send their entry of ``values`` (R, N[, d]) at
        sample k."""
        start = time.perf_counter()
        senders = np.asarray(senders, dtype=bool)
        if self.clean and senders.all():  # everyone sends, nothing lost, late or cut
            self.transmissions += 1
            self._put(self.listens, values, self._fanin)
            self.wall_s += time.perf_counter() - start
            return
        if self._silent:
            senders = senders.copy()
            for r, i, first, last in self._silent:
                if first <= k <= last:
                    senders[r, i] = False  # a silent robot sends nothing, and is not counted
        sending = senders.any(axis=1)  # (R,): runs where anybody sends
        if sending.any():
            self.transmissions += senders
            links = self.listens & senders[:, None, :]  # listens[r, i, j] and j sends
            for r, i, j, first, last in self._down:
                if first <= k <= last and links[r, i, j]:
                    links[r, i, j] = False
                    self.cut[r, i] += 1
            for r in np.flatnonzero((self.loss > 0) & sending):  # each run's own draws
                dropped = links[r] & (self.rngs[r].random(links.shape[1:]) < self.loss[r])
                self.lost[r] += dropped.sum(axis=1)
                links[r] &= ~dropped
            late = self.delay > 0
            if late.any():
                due = np.where(late & sending, k + self.delay, -1)  # -1: nothing pending
                if (due >= 0).any():
                    first = int(due[due >= 0].min())
                    entry = (first, due, links & late[:, None, None], np.array(values, float))
                    self._pending.append(entry)
            if not late.all():
                self._put(links & ~late[:, None, None], values)
        self._deliver(k)
        self.wall_s += time.perf_counter() - start

    def prime(self, values: np.ndarray) -> None:
        """Every link's inbox holds ``values`` (R, N[, d]) (what each robot knows of its neighbours
        at the start), whatever the faults: no message is sent or counted."""
        self._put(self.listens, values)
        self.delivered[:] = 0

    def receive(self, k: int) -> np.ndarray:
        """(R, N, N[, d]) latest values delivered by sample k (NaN: nothing received yet): the
        network's own inbox, to read at once (later deliveries overwrite it in place)."""
        start = time.perf_counter()
        self._deliver(k)
        self.wall_s += time.perf_counter() - start
        return self.inbox

    def _deliver(self, k: int) -> None:
        """Deliver the delayed messages due by sample k (in sending order, per run)."""
        kept = []
        for entry in self._pending:
            first, due, links, values = entry
            if first > k:  # nothing of it due yet (runs of other delays wait longer)
                kept.append(entry)
                continue
            now = (due >= 0) & (due <= k)
            self._put(links & now[:, None, None], values)
            due = np.where(now, -1, due)
            if (due >= 0).any():
                kept.append((int(due[due >= 0].min()), due, links, values))
        self._pending = kept

    @functools.cached_property
    def clean(self) -> bool:
        """No message of any run can be lost, delayed or cut, and no robot falls silent (fixed once
        the network is configured and in use)."""
        return not (
            self._silent or self._down or self._pending or self.loss.any() or self.delay.any()
        )

    @functools.cached_property
    def _fanin(self) -> np.ndarray:
        """(R, N) links into each receiver."""
        return np.count_nonzero(self.listens, axis=2)

    def _put(self, links: np.ndarray, values: np.ndarray, fanin: np.ndarray | None = None) -> None:
        """Deliver values[r, j] to every i with links[r, i, j], in place (``fanin``: the links'
        count per receiver, where known)."""
        values = np.asarray(values, dtype=float)
        if values.ndim == 3:  # a vector per sender: inbox (R, N, N, d)
            if self.inbox.ndim == 3:
                self.inbox = np.full((*self.listens.shape, values.shape[2]), np.nan)
            np.copyto(self.inbox, values[:, None], where=links[..., None])
        else:
            np.copyto(self.inbox, values[:, None, :], where=links)
        self.delivered += np.count_nonzero(links, axis=2) if fanin is None else fanin

    def counts(self, r: int) -> dict[str, np.ndarray]:
        """Run r's counts: (N,) transmissions, messages lost and cut."""
        return {
            "transmissions": self.transmissions[r].copy(),
            "messages_lost": self.lost[r].copy(),
            "messages_cut": self.cut[r].copy(),
        }


class Events:
    """Every control computation of every robot of R runs, as sample indices.

    Attributes:
        shape: (R, N).
    """

    def __init__(self, runs: int, n: int) -> None:
        self.shape = (runs, n)
        self._samples: list[int] = []
        self._robots: list[np.ndarray] = []

    def record(self, k: int, robots: np.ndarray) -> None:
        """Robots where ``robots`` (R, N) is true computed at sample k."""
        self._samples.append(k)
        self._robots.append(np.array(robots, dtype=bool))

    def mask(self) -> tuple[np.ndarray, np.ndarray]:
        """(E,) samples recorded and (E, R, N) who computed at each."""
        if not self._samples:
            return np.zeros(0, dtype=int), np.zeros((0, *self.shape), dtype=bool)
        return np.array(self._samples), np.stack(self._robots)

    def of_run(self, r: int) -> list[np.ndarray]:
        """Run r's events: per robot, the samples at which it computed."""
        ks, due = self.mask()
        return [ks[due[:, r, i]] for i in range(self.shape[1])]


def inter_event_times(samples: list[np.ndarray], h: float) -> list[np.ndarray]:
    """Per robot, the times between consecutive events [s] of its event samples."""
    return [np.diff(s) * h for s in samples]


def max_events_per_sample(samples: list[np.ndarray]) -> int:
    """Most events one robot logged in a single sample, of its event samples (Zeno check: must
    be 1)."""
    return max(
        (int(np.unique(s, return_counts=True)[1].max()) for s in samples if len(s)), default=0
    )
