"""Input set 7's road memory: a rear wheel drives over the road its front wheel touched a wheelbase ago.

Below the friction peak a wheel cannot tell ice from asphalt (its slip at a low utilised friction looks
the same on a stiff tyre); a wheel whose tyre saturates can (ABS on the front axle, which carries most
of the brake force). The car's own geometry says where that evidence applies next: the rear wheel of
the same side reaches the same patch of road after the car has travelled one ``wheelbase``. So while
the same-side front wheel read ice there (its estimate below the ice band's upper edge, 0.2, the
``road_class`` boundary), a rear wheel reports the lower of its own estimate and the front's; otherwise
its own. Ice evidence only: a front wheel's higher readings never lower a rear wheel (on the foreign
suite's dev part, carrying snow readings too gained on normal runs but made asphalt and split runs up
to 1.6 points worse; ice readings alone made no run more than 0.5 points worse).

What travels upward is the front wheel's friction floor (friction_floor.py), not its estimate: the
friction the front tyre has used there is a lower bound of that patch's peak, so the rear wheel reports
at least the front's floor. It lifts rear wheels that brake too gently to see their road: a car whose
brakes favour the front axle (the dev part's suv_3400 on asphalt: 54.3 / 60.8 -> 44.4 / 28.7 %) and
the rear of a split road's high side (estate_2000 9.8 -> 0.7 %). Dev part, set 7 mean outliers normal /
ABS / jump / split: 32.8 / 1.6 / 7.3 / 5.4 -> 30.2 / 1.6 / 7.0 / 1.8 %, no run worse, and better or
equal at 3-8x sensor noise, -3 to +5 bar pressure offsets and 20 % pressure gain errors.

The memory is a ring of ``BIN_LENGTH`` bins of road behind the front axle, the distance travelled
integrated from the vehicle speed at every point of the sample grid (``vx * sample_time``, ``vx`` floored
at 0); each bin holds the front wheels' estimates from the first sample that reaches it (bins the car
skipped at speed get that sample's too), and their floors. Wheelbases beyond ``WHEELBASE_MAX`` switch it off (the
C twin sizes its ring by it). Constants are the project's choice; the paper estimates each wheel alone.
"""

from __future__ import annotations

import math

from .road_class import ICE_MAX  # a front estimate below it is ice evidence

BIN_LENGTH = 0.05  # m of road per bin
WHEELBASE_MAX = 10.0  # m, longer wheelbases leave the memory off
STATE_FIELDS = ("distance", "filled", "front", "front_floor", "evidence_bin")


def bins(wheelbase: float) -> int:
    """Bins of the ring for a ``wheelbase`` [m] (at most ``WHEELBASE_MAX``): the wheelbase and two more."""
    return math.ceil(min(wheelbase, WHEELBASE_MAX) / BIN_LENGTH) + 2


def is_evidence(front: float, floor: float) -> bool:
    """True if a bin holding a front wheel's estimate ``front`` [1] and floor ``floor`` [1] can move its
    rear wheel: an ice reading or a floor. Bins that are not (NaN counts as no ice) all act alike."""
    return front < ICE_MAX or floor != 0.0


class RoadMemory:
    """The front wheels' estimates over the last wheelbase of road, and the rear wheels' reading of it.

    Only bins with evidence (:func:`is_evidence`) can change a rear wheel, and every other bin acts
    alike (neither comparison of :meth:`_rear` holds, the floor compares as 0), so once the last bin
    with evidence lies a whole ring behind, a sample without evidence skips the ring: its bins would
    change nothing a later read can tell (``evidence_bin``; tests/test_estimator_fast_paths.py).
    """

    def __init__(self, wheelbase: float, sample_time: float, mu_default: float) -> None:
        """``wheelbase`` [m] and ``sample_time`` [s] of the calibration; ``mu_default`` [1] fills the ring."""
        self.wheelbase = wheelbase
        self.sample_time = sample_time
        self.active = wheelbase <= WHEELBASE_MAX
        self.size = bins(wheelbase)
        self.distance = 0.0  # m travelled since the first sample
        self.filled = -1  # the last bin written (absolute index)
        self.front = [float(mu_default)] * (2 * self.size)  # per bin: fl, fr
        self.front_floor = [0.0] * (2 * self.size)  # per bin: the fl, fr friction floors (0: none)
        # The last bin (absolute index) written with evidence; the ring holds none while it is at
        # most filled - size. The fill with mu_default is bins -size .. -1.
        self.evidence_bin = -1 if is_evidence(float(mu_default), 0.0) else -1 - self.size

    def follow(self, mu: list[float], vx: float, floors: list[float]) -> list[float]:
        """Record the front estimates of ``mu`` [fl, fr, rl, rr] and the front ``floors`` [1] (four wheels,
        friction_floor.py) at this sample (speed ``vx`` [m/s]) and return the published estimates: the
        rear ones lowered to the same-side front's ice reading of the road under them and raised to the
        front's floor there. Switched off (an overlong wheelbase), it records nothing."""
        if not self.active:
            return mu
        self.distance += (vx if vx > 0.0 else 0.0) * self.sample_time
        current = math.floor(self.distance / BIN_LENGTH)
        # is_evidence of either front wheel, written out (two calls less at every grid sample)
        evidence = mu[0] < ICE_MAX or mu[1] < ICE_MAX or floors[0] != 0.0 or floors[1] != 0.0
        if evidence or self.evidence_bin > self.filled - self.size:
            self._record(current, mu, floors)
            if evidence and current > self.filled:
                self.evidence_bin = current
        self.filled = current
        behind = self.distance - self.wheelbase
        if behind < 0.0:
            return mu
        if self.evidence_bin <= current - self.size and not (mu[2] < 0.0 or mu[3] < 0.0):
            return mu  # no bin has evidence: the rears keep theirs (a floor of 0 lifts no estimate >= 0)
        return self._rear(mu, 2 * (math.floor(behind / BIN_LENGTH) % self.size))

    def _record(self, current: int, mu: list[float], floors: list[float]) -> None:
        """Write the front estimates and floors into the bins after ``filled`` up to ``current``."""
        for k in range(max(self.filled + 1, current - self.size + 1), current + 1):
            j = 2 * (k % self.size)
            self.front[j] = mu[0]
            self.front[j + 1] = mu[1]
            self.front_floor[j] = floors[0]
            self.front_floor[j + 1] = floors[1]

    def _rear(self, mu: list[float], j: int) -> list[float]:
        """``mu`` with each rear wheel lowered to the ice reading of ring entry ``j`` (its side's) and
        raised to the floor there."""
        published = list(mu)
        for side in (0, 1):
            front = self.front[j + side]
            if front < ICE_MAX and front < published[2 + side]:
                published[2 + side] = front
            floor = self.front_floor[j + side]
            if floor > published[2 + side]:
                published[2 + side] = floor
        return published
