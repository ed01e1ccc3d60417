"""The communication layer: who sends what to whom and when, and what it costs.

Laws use it rather than write it: a ``Network`` carries broadcasts along the edges of a directed
graph (optionally losing or delaying them) and counts every transmission; ``Events`` logs every
control computation (event) of every robot and gives the inter-event times and the Zeno check; the
``Periodic``, ``EventTriggered`` and ``SelfTriggered`` schedules decide when a robot computes and
when it sends. Time is counted in samples k of the sampling period h.
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np


class Network:
    """Broadcasts over a directed graph, with optional packet loss and delay, links that drop out
    and robots that fall silent (a scenario's ``[faults]``, :meth:`configure`).

    Args:
        listens: (N, N) boolean, ``listens[i, j]`` when robot i receives what robot j sends.
        rng: generator for packet loss (the seed tree's ``network`` stream).
        loss: probability that one message on one link is lost.
        delay: samples between a send and its delivery.

    Values are (N,) or (N, d): one number or one vector per sender. ``wall_s`` sums the wall time
    spent in it (the runner reports it apart from the law's).
    """

    def __init__(
        self, listens: np.ndarray, rng: np.random.Generator, loss: float = 0.0, delay: int = 0
    ) -> None:
        self.listens = np.asarray(listens, dtype=bool)
        self.rng, self.loss, self.delay = rng, loss, delay
        n = len(self.listens)
        self.inbox = np.full((n, n), np.nan)  # inbox[i, j]: latest value robot i has from robot j
        self.transmissions = np.zeros(n, dtype=int)  # broadcasts sent, per sender
        self.delivered = np.zeros(n, dtype=int)  # messages received, per receiver
        self.lost = np.zeros(n, dtype=int)  # messages lost, per receiver
        self.cut = np.zeros(n, dtype=int)  # messages on a link that was down, per receiver
        self.wall_s = 0.0
        self._pending: list[tuple[int, np.ndarray, np.ndarray]] = []  # (due sample, links, values)
        self._down: list[tuple[int, int, int, int]] = []  # (i, j, first, last sample) i hears no j
        self._silent: list[tuple[int, int, int]] = []  # (robot, first, last sample) sending nothing

    def configure(self, faults, period: float) -> None:
        """Apply a scenario's ``[faults]`` (``schema.Faults``) at the sampling period [s]: its loss
        and delay, its links down and its silent robots over their windows (in samples k with
        start <= k h < end)."""
        self.loss, self.delay = faults.loss, faults.delay

        def window(start: float, end: float) -> tuple[int, int]:
            last = math.ceil(end / period - 1e-9) - 1 if math.isfinite(end) else 2**62
            return math.ceil(start / period - 1e-9), last

        self._down = [(f.to - 1, f.source - 1, *window(f.start, f.end)) for f in faults.links]
        self._silent = [
            (f.robot - 1, *window(f.start, f.end)) for f in faults.robots if f.fault == "silent"
        ]

    def broadcast(self, k: int, senders: np.ndarray, values: np.ndarray) -> None:
        """Robots where ``senders`` is true send their entry of ``values`` (N,) at sample k."""
        start = time.perf_counter()
        senders = np.asarray(senders, dtype=bool)
        if self._silent:
            senders = senders.copy()
            for i, first, last in self._silent:
                if first <= k <= last:
                    senders[i] = False  # a silent robot sends nothing, and is not counted
        if senders.any():
            self.transmissions += senders
            links = self.listens & senders  # listens[i, j] and j sends
            for i, j, first, last in self._down:
                if first <= k <= last and links[i, j]:
                    links[i, j] = False
                    self.cut[i] += 1
            if self.loss > 0:
                dropped = links & (self.rng.random(links.shape) < self.loss)
                self.lost += dropped.sum(axis=1)
                links &= ~dropped
            if self.delay:
                self._pending.append((k + self.delay, links, np.array(values, dtype=float)))
            else:
                self._put(links, values)
        self._deliver(k)
        self.wall_s += time.perf_counter() - start

    def prime(self, values: np.ndarray) -> None:
        """Every link's inbox holds ``values`` (what each robot knows of its neighbours at the
        start), whatever the faults: no message is sent or counted."""
        self._put(self.listens, values)
        self.delivered[:] = 0

    def receive(self, k: int) -> np.ndarray:
        """(N, N) latest values delivered by sample k (NaN: nothing received yet): the network's
        own inbox, to read at once (later deliveries overwrite it in place)."""
        start = time.perf_counter()
        self._deliver(k)
        self.wall_s += time.perf_counter() - start
        return self.inbox

    def _deliver(self, k: int) -> None:
        """Deliver the delayed messages due by sample k (in sending order)."""
        if self._pending and self._pending[0][0] <= k:
            due = [m for m in self._pending if m[0] <= k]
            self._pending = [m for m in self._pending if m[0] > k]
            for _, links, values in due:
                self._put(links, values)

    def _put(self, links: np.ndarray, values: np.ndarray) -> None:
        """Deliver values[j] to every i with links[i, j], in place."""
        values = np.asarray(values, dtype=float)
        if values.ndim == 2:  # a vector per sender: inbox (N, N, d)
            if self.inbox.ndim == 2:
                self.inbox = np.full((*self.listens.shape, values.shape[1]), np.nan)
            np.copyto(self.inbox, values[None], where=links[..., None])
        else:
            np.copyto(self.inbox, values, where=links)
        self.delivered += np.count_nonzero(links, axis=1)


@dataclass
class Events:
    """Every control computation of every robot, as sample indices.

    Attributes:
        n: number of robots.
        samples: list per robot of the samples at which it computed its control.
    """

    n: int
    samples: list[list[int]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.samples = [[] for _ in range(self.n)]

    def record(self, k: int, robots: np.ndarray) -> None:
        """Robots where ``robots`` is true computed at sample k."""
        for i in np.flatnonzero(robots):
            self.samples[i].append(k)

    @property
    def computations(self) -> np.ndarray:
        """(N,) number of events of each robot."""
        return np.array([len(s) for s in self.samples])

    def inter_event_times(self, h: float) -> list[np.ndarray]:
        """Per robot, the times between consecutive events [s]."""
        return [np.diff(np.array(s)) * h for s in self.samples]

    def max_events_per_sample(self) -> int:
        """Most events one robot logged in a single sample (Zeno check: must be 1)."""
        return max(
            (int(np.unique(s, return_counts=True)[1].max()) for s in self.samples if s), default=0
        )


class Periodic:
    """Law (12) sampled at h: every robot computes and sends at every sample."""

    sends_every_sample = True

    def __init__(self, n: int) -> None:
        self._all = np.ones(n, dtype=bool)

    def due(self, k: int, trigger: np.ndarray | None = None) -> np.ndarray:
        """All robots are due."""
        return self._all.copy()


class EventTriggered:
    """Trigger checked at every sample on continuously monitored states (Theorem 1).

    A robot computes when its trigger function is positive, and at the first sample. Its state is
    sent to its neighbours at every sample, because they monitor it to evaluate their triggers.
    """

    sends_every_sample = True

    def __init__(self, n: int) -> None:
        self._started = np.zeros(n, dtype=bool)

    def due(self, k: int, trigger: np.ndarray) -> np.ndarray:
        """Robots whose trigger function f_i(t_k) > 0, or that have not computed yet."""
        due = (np.asarray(trigger) > 0) | ~self._started
        self._started |= due
        return due


class SelfTriggered:
    """Next event predicted at the current one (Theorem 2): no monitoring between events.

    A robot sends its state only at its own events.
    """

    sends_every_sample = False

    def __init__(self, n: int) -> None:
        self.next_sample = np.zeros(n, dtype=int)

    def due(self, k: int, trigger: np.ndarray | None = None) -> np.ndarray:
        """Robots whose predicted event is at or before sample k."""
        return self.next_sample <= k

    def schedule(self, k: int, robots: np.ndarray, interval: np.ndarray, h: float) -> None:
        """Set the next event of ``robots`` to the first sample at or after k h + interval [s]."""
        steps = np.maximum(1, np.ceil(np.asarray(interval) / h - 1e-9)).astype(int)
        self.next_sample = np.where(robots, k + steps, self.next_sample)
