"""Input set 7's friction floor: a wheel that has just used more friction than a road class allows is not on it.

``mu_used`` (physics.py) is the friction a tyre transmits, from the wheel-spin balance: the road's peak
is at least that, whatever the tyre law. So once a wheel has used more than the ice band allows
(``mu_used`` >= 0.2, the first ``road_class`` boundary) its road is not ice, and beyond the snow band
(>= 0.5) it is neither ice nor snow; the published estimate is then at least the reference value of
the lowest class left (snow 0.35, asphalt 0.9: :data:`.road_class.REFERENCE_MU`, the values input set 7
is trained on). The network cannot keep that evidence: its inputs are buffer means of the last
``buffer_length`` samples, and a wheel that the ABS releases (the high side of a split road, where
the other side limits the yaw moment) or that brakes gently on a soft tyre soon looks like one on a
slippery road.

Evidence must last, ages and ends where the road changes:

- a wheel's used friction counts once it has stayed beyond a class's band for ``buffer_length``
  refreshed samples in a row (a single buffer mean is noisy: the load transfer reads the deceleration
  dVx, whose buffer mean carries the speed sensor's noise);
- a wheel's evidence is the highest floor it earned over about the last ``WINDOW`` [s] of the present
  braking (``BLOCKS`` block values, so it reaches back between ``WINDOW * (BLOCKS - 1) / BLOCKS`` and
  ``WINDOW``); a braking's end clears it;
- a wheel whose brake demand exceeds the force the road returns (``brake_norm - mu_used >
  SATURATION_MARGIN``: it spins down into its peak) is at the peak of the road it is on now, which may
  be a new one (a mu jump): its evidence is dropped, and none is taken for ``buffer_length`` samples,
  whose buffer means still mix in the old road. So is a locking wheel (mean slip > ``LOCK_SLIP``): a
  wheel that stands still reads its brake's capacity as ``mu_used``, not the road's force, and a heavy
  wheel can lock on a new road so fast that its buffer means never show the saturation (the dev
  part's suv_3400 at its jump to ice: brake_norm - mu_used at most 0.093 while the front wheels locked
  within 20 ms; without the lock rule they kept asphalt's floor for 0.8 s on ice).

Decided on the foreign suite's dev part (set 7 with the road memory and the offset-trained weights,
mean outliers normal / ABS / jump / split, `roadmu evaluate --suite foreign --part dev`; noise and
offsets by `roadmu sweep` over the same runs): without a floor 35.7 / 1.6 / 6.7 / 14.3 %; the floor
without the persistence rule 30.8 / 1.6 / 7.7 / 3.5 %, but under 3x and 5x sensor noise its ABS runs
read 19.4 and 50.7 % (6.7 and 14.1 without a floor): the highest of many noisy buffer means crosses
the snow band on a snow road; with it (shipped) 32.8 / 1.6 / 7.7 / 5.4 %, and at 3x / 5x / 8x noise
as good as or better than no floor in every family (ABS 6.7 / 13.9 / 21.5 %); the lock rule then
took the jumps from 7.7 to 7.3 % (suv_3400 19.7 -> 18.0), nothing else moved. Prototyped offline
first: a margin of 0.15 instead of 0.1 made the jumps worse (11.9 against 7.3 %), a 0.75 s window
the splits (4.3 against 3.2 %), and the raw ``mu_used`` as the floor instead of a class value did
nothing (the high sides of the split roads use 0.6-0.8: below the asphalt band). Constants are the
project's choice; the paper estimates each wheel from its features alone. The floor trusts the
calibration: a brake gain or a pressure reading too high reads as friction used.
"""

from __future__ import annotations

from .features import FEATURE_NAMES
from .road_class import ASPHALT, ICE_MAX, REFERENCE_MU, SNOW, SNOW_MAX  # more used than a MAX: not that class

WINDOW = 1.0  # s, how long a wheel's evidence lasts
BLOCKS = 4  # block values over the window
SATURATION_MARGIN = 0.1  # 1, brake_norm - mu_used beyond which a wheel is at its road's peak
LOCK_SLIP = 0.5  # 1, a mean slip beyond this: the wheel is locking
MU_USED = FEATURE_NAMES.index("mu_used")
SLIP = FEATURE_NAMES.index("slip")
BRAKE_NORM = FEATURE_NAMES.index("brake_norm")
STATE_FIELDS = ("evidence", "age", "settle", "runs", "armed")


def block_samples(sample_time: float) -> int:
    """Grid samples per block for a ``sample_time`` [s] (at least one)."""
    return max(1, round(WINDOW / BLOCKS / sample_time))


def age_blocks(evidence: list, age: int, samples: int, empty: float | bool) -> int:
    """One more grid sample of ``evidence`` (``BLOCKS`` values per wheel, the newest first) whose newest
    block holds ``age`` samples: every ``samples`` grid samples the oldest blocks give way to ``empty``
    new ones. Returns the new age (the friction ceiling ages its evidence the same way)."""
    age += 1
    if age < samples:
        return age
    for base in range(0, 4 * BLOCKS, BLOCKS):
        evidence[base + 1 : base + BLOCKS] = evidence[base : base + BLOCKS - 1]
        evidence[base] = empty
    return 0


class FrictionFloor:
    """Per wheel, the friction used over the last second of braking, and the floor it puts under mu."""

    def __init__(self, sample_time: float, buffer_length: int) -> None:
        """``sample_time`` [s] of the grid and ``buffer_length`` [samples] of the buffer means."""
        self.block_samples = block_samples(sample_time)
        self.hold_samples = int(buffer_length)  # settling after a saturation, and the persistence
        self.evidence = [0.0] * (4 * BLOCKS)  # per wheel its BLOCKS block floors [1], the newest first
        self.age = 0  # grid samples in the newest block
        self.settle = [0] * 4  # per wheel: grid samples left without evidence after a saturation
        self.runs = [0] * 8  # per wheel: refreshed samples in a row beyond the ice band, beyond snow
        self.armed = False  # a braking is in progress (the state is not the cleared one)
        self.floors = [0.0] * 4  # each wheel's floor [1] at the last sample (0: none); not state

    def clear(self) -> None:
        """Forget every wheel's evidence (a braking ended)."""
        self.evidence = [0.0] * (4 * BLOCKS)
        self.age = 0
        self.settle = [0] * 4
        self.runs = [0] * 8
        self.armed = False

    def apply(
        self, mu: list[float], braking: bool, features: list[list[float]], updated: list[bool]
    ) -> list[float]:
        """Take this grid sample's evidence (``features`` rows of the ``updated`` wheels) and return
        ``mu`` [fl, fr, rl, rr] raised to each wheel's floor (``floors`` keeps them for the road
        memory). Outside braking: cleared, ``mu`` as is."""
        if not braking:
            if self.armed:
                self.clear()
            self.floors = [0.0] * 4
            return mu
        self.armed = True
        self.age = age_blocks(self.evidence, self.age, self.block_samples, 0.0)
        published = list(mu)
        floors = self.floors = [0.0] * 4
        for wheel in range(4):
            if self.settle[wheel]:
                self.settle[wheel] -= 1
            if updated[wheel]:
                self._take(wheel, features[wheel])
            base = BLOCKS * wheel
            floor = floors[wheel] = max(self.evidence[base : base + BLOCKS])
            if floor > published[wheel]:
                published[wheel] = floor
        return published

    def _take(self, wheel: int, row: list[float]) -> None:
        """A refreshed sample of ``wheel``: its saturation drops the evidence, else its used friction
        counts once it has lasted ``hold_samples`` refreshed samples in a row."""
        used = row[MU_USED]
        base, run = BLOCKS * wheel, 2 * wheel
        if row[BRAKE_NORM] - used > SATURATION_MARGIN or row[SLIP] > LOCK_SLIP:
            self.evidence[base : base + BLOCKS] = [0.0] * BLOCKS
            self.settle[wheel] = self.hold_samples
            self.runs[run] = self.runs[run + 1] = 0
            return
        if self.settle[wheel]:
            return
        self.runs[run] = self.runs[run] + 1 if used >= ICE_MAX else 0
        self.runs[run + 1] = self.runs[run + 1] + 1 if used >= SNOW_MAX else 0
        if self.runs[run + 1] >= self.hold_samples:
            floor = REFERENCE_MU[ASPHALT]
        elif self.runs[run] >= self.hold_samples:
            floor = REFERENCE_MU[SNOW]
        else:
            return
        if floor > self.evidence[base]:
            self.evidence[base] = floor
