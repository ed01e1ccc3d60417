"""What many runs say of a promise: interval estimates of its pass rate (statistical model
checking's tools, as UPPAAL SMC and PRISM use them).

- Clopper-Pearson: the exact binomial interval of a pass rate from k passes in n runs.
- Okamoto (Chernoff-Hoeffding): n >= ln(2 / delta) / (2 epsilon^2) runs put the true pass rate
  within epsilon of the measured one with confidence 1 - delta, whatever it is.
- Wald's sequential probability ratio test: is the pass rate at least p0? Decided as soon as the
  runs so far allow, with error rates delta either way outside the indifference region
  [p0 - epsilon, p0 + epsilon].
"""

import math
from dataclasses import dataclass

CONFIDENCE = 0.95
EPSILON = DELTA = 0.05  # the statistical model checkers' usual half-width and error rate
ROUND = 32  # runs between two looks of a sequential test (a look after every run decides the same)


def clopper_pearson(passed: int, runs: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The exact (conservative) interval of a pass rate: [low, high] holds the true rate with at
    least ``confidence``; [0, 1] for no runs."""
    if runs == 0:
        return 0.0, 1.0
    from scipy.special import betaincinv  # the beta quantile (scipy.stats costs 0.8 s to import)

    a = 1 - confidence
    low = 0.0 if passed == 0 else float(betaincinv(passed, runs - passed + 1, a / 2))
    high = 1.0 if passed == runs else float(betaincinv(passed + 1, runs - passed, 1 - a / 2))
    return low, high


def okamoto(epsilon: float, delta: float) -> int:
    """Runs that bound the pass rate's error by ``epsilon`` with confidence 1 - ``delta``."""
    return math.ceil(math.log(2 / delta) / (2 * epsilon**2))


@dataclass
class SPRT:
    """Wald's test of H0: P(pass) >= p0 + epsilon against H1: P(pass) <= p0 - epsilon, each
    wrongly accepted with probability at most ``delta``.

    Attributes:
        p0: the threshold; epsilon: the indifference region's half-width; delta: the error rates.
        passed, runs: what it has seen.
    """

    p0: float
    epsilon: float
    delta: float
    passed: int = 0
    runs: int = 0

    def add(self, passed: bool) -> None:
        """One more run."""
        self.passed += bool(passed)
        self.runs += 1

    @property
    def llr(self) -> float:
        """log(L(H1) / L(H0)) of the runs so far."""
        high = min(self.p0 + self.epsilon, 1 - 1e-12)
        low = max(self.p0 - self.epsilon, 1e-12)
        fails = self.runs - self.passed
        return self.passed * math.log(low / high) + fails * math.log((1 - low) / (1 - high))

    @property
    def decision(self) -> bool | None:
        """True: P(pass) >= p0 accepted; False: P(pass) < p0 accepted; None: not yet."""
        llr = self.llr
        if llr >= math.log((1 - self.delta) / self.delta):
            return False
        if llr <= math.log(self.delta / (1 - self.delta)):
            return True
        return None

    def verdict(self) -> str:
        """What the test says, in words."""
        d = self.decision
        if self.runs == 0:
            return "n/a: no run could judge it"
        if d is None:
            return f"undecided after {self.runs} runs (P(pass) = {self.p0:g} +- {self.epsilon:g})"
        side = ">=" if d else "<"
        return (
            f"P(pass) {side} {self.p0:g}, decided after {self.runs} runs (errors <= "
            f"{self.delta:g} outside [{self.p0 - self.epsilon:g}, {self.p0 + self.epsilon:g}])"
        )
