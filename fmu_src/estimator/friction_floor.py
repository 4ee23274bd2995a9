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
from .state import restore, snapshot

WINDOW = 1.0  # s, how long a wheel's evidence lasts
BLOCKS = 4  # block values over the window
SATURATION_MARGIN = 0.1  # 1, brake_norm - mu_used beyond which a wheel is at its road's peak
LOCK_SLIP = 0.5  # 1, a mean slip beyond this: the wheel is locking
MU_USED = FEATURE_NAMES.index("mu_used")
SLIP = FEATURE_NAMES.index("slip")
BRAKE_NORM = FEATURE_NAMES.index("brake_norm")
STATE_FIELDS = ("evidence", "age", "settle", "runs", "armed")
_SETTLED = [0] * 4  # settle when no wheel is settling
_NO_FLOORS = [0.0] * 4  # floors when no wheel has evidence
SNOW_MU, ASPHALT_MU = REFERENCE_MU[SNOW], REFERENCE_MU[ASPHALT]  # 1, the floors beyond the ice, snow bands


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
        # Each wheel's floor [1] (0: none): the largest of its block floors, kept as they change
        # (derived from ``evidence``, so not state: :meth:`set_state` recomputes it).
        self.floors = [0.0] * 4

    def clear(self) -> None:
        """Forget every wheel's evidence (a braking ended)."""
        self.evidence = [0.0] * (4 * BLOCKS)
        self.age = 0
        self.settle = [0] * 4
        self.runs = [0] * 8
        self.armed = False
        self.floors = [0.0] * 4

    def get_state(self) -> dict:
        """The evolving fields (STATE_FIELDS) as plain data."""
        return snapshot(self, STATE_FIELDS)

    def set_state(self, data: dict) -> None:
        """Restore :meth:`get_state`'s data, and the floors it implies."""
        restore(self, STATE_FIELDS, data)
        self.floors = self._block_maxima()

    def apply(
        self, mu: list[float], braking: bool, features: list[list[float]], updated: list[bool]
    ) -> list[float]:
        """Take this grid sample's evidence (``features`` rows of the ``updated`` wheels) and return
        ``mu`` [fl, fr, rl, rr] raised to each wheel's floor (``floors`` keeps them for the road
        memory). Outside braking: cleared, ``mu`` as is."""
        if not braking:
            if self.armed:
                self.clear()
            return mu
        self.armed = True
        self.age = age_blocks(self.evidence, self.age, self.block_samples, 0.0)
        if self.age == 0:  # the blocks moved on: the oldest block floors are gone
            self.floors = self._block_maxima()
        if self.settle != _SETTLED:
            self.settle = [count - 1 if count else 0 for count in self.settle]
        if True in updated:
            self._take(features, updated)
        if self.floors == _NO_FLOORS and min(mu) >= 0.0:
            return mu  # what the raise below gives: no wheel has a floor above its estimate (NaN too)
        # max(floor, m) as the comparison the floors were first applied with (NaN stays NaN)
        return [floor if floor > m else m for m, floor in zip(mu, self.floors)]

    def _take(self, features: list[list[float]], updated: list[bool]) -> None:
        """The refreshed samples of the ``updated`` wheels (their ``features`` rows), in one pass: a
        wheel's saturation drops its evidence, else its used friction counts once it has lasted
        ``hold_samples`` refreshed samples in a row."""
        runs, settle, evidence, hold = self.runs, self.settle, self.evidence, self.hold_samples
        for wheel, row in enumerate(features):
            if not updated[wheel]:
                continue
            used = row[MU_USED]
            if row[BRAKE_NORM] - used > SATURATION_MARGIN or row[SLIP] > LOCK_SLIP:
                self._saturated(wheel)
                continue
            if settle[wheel]:
                continue
            run = 2 * wheel
            beyond_ice = runs[run] = runs[run] + 1 if used >= ICE_MAX else 0
            beyond_snow = runs[run + 1] = runs[run + 1] + 1 if used >= SNOW_MAX else 0
            if beyond_snow >= hold:
                floor = ASPHALT_MU
            elif beyond_ice >= hold:
                floor = SNOW_MU
            else:
                continue
            base = BLOCKS * wheel
            if floor > evidence[base]:  # the newest block floor rises, and the wheel's floor with it
                evidence[base] = floor
                if floor > self.floors[wheel]:  # (the largest block is this one or as before)
                    self._set_floor(wheel, floor)

    def _saturated(self, wheel: int) -> None:
        """``wheel`` is at its road's peak: its evidence goes, and none is taken while it settles."""
        base, run = BLOCKS * wheel, 2 * wheel
        self.evidence[base : base + BLOCKS] = [0.0] * BLOCKS
        self.settle[wheel] = self.hold_samples
        self.runs[run] = self.runs[run + 1] = 0
        self._set_floor(wheel, 0.0)

    def _set_floor(self, wheel: int, floor: float) -> None:
        """``floors[wheel] = floor`` [1] in a new list: the road memory may hold the previous one."""
        if floor != self.floors[wheel]:
            floors = list(self.floors)
            floors[wheel] = floor
            self.floors = floors

    def _block_maxima(self) -> list[float]:
        """Each wheel's floor [1] from its block floors."""
        return [max(self.evidence[base : base + BLOCKS]) for base in range(0, 4 * BLOCKS, BLOCKS)]
