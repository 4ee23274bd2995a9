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

Evidence ages and roads change:

- the evidence of a wheel is the largest ``mu_used`` of its refreshed samples over about the last
  ``WINDOW`` [s], inside the present braking (kept as ``BLOCKS`` block maxima, so it reaches back
  between ``WINDOW * (BLOCKS - 1) / BLOCKS`` and ``WINDOW``); a braking's end clears it;
- a wheel whose brake demand exceeds the force the road returns (``brake_norm - mu_used >
  SATURATION_MARGIN``: the wheel spins down into its peak) is at the peak of the road it is on now,
  which may be a new one (a mu jump): its evidence is dropped, and none is taken for ``buffer_length``
  samples, whose buffer means still mix in the old road.

Decided on the foreign suite's dev part (set 7 with the road memory, mean outliers normal / ABS /
jump / split, prototyped offline on the FMU's recorded estimates with a 1 s sliding maximum): without
the floor 34.7 / 1.6 / 6.3 / 14.3 %; with it 29.7 / 1.6 / 7.3 / 3.2 % (the high sides of the split
roads, suv_3400's soft tyre on asphalt 77.9 -> 25 %); a margin of 0.15 instead of 0.1 29.7 / 1.6 /
11.9 / 2.3 %, a 0.75 s window 29.8 / 1.6 / 7.1 / 4.3 %; the raw ``mu_used`` as the floor instead of
a class value 34.7 / 1.6 / 6.3 / 14.3 % (the high sides use 0.6-0.8: below the asphalt band).
Constants are the project's choice; the paper estimates each wheel from its features alone. The
floor relies on the calibration: a brake gain or pressure reading too high reads as friction used.
"""

from __future__ import annotations

from .features import FEATURE_NAMES
from .road_class import ASPHALT, BOUNDARIES, REFERENCE_MU, SNOW

WINDOW = 1.0  # s, how long a wheel's evidence lasts
BLOCKS = 4  # block maxima over the window
SATURATION_MARGIN = 0.1  # 1, brake_norm - mu_used beyond which a wheel is at its road's peak
ICE_MAX = float(BOUNDARIES[0])  # 1, more than this used: not ice
SNOW_MAX = float(BOUNDARIES[1])  # 1, more than this used: not snow
MU_USED = FEATURE_NAMES.index("mu_used")
BRAKE_NORM = FEATURE_NAMES.index("brake_norm")
STATE_FIELDS = ("evidence", "age", "settle", "armed")


def block_samples(sample_time: float) -> int:
    """Grid samples per block for a ``sample_time`` [s] (at least one)."""
    return max(1, round(WINDOW / BLOCKS / sample_time))


def floor_of(evidence: float) -> float:
    """The smallest estimate [1] that the friction ``evidence`` [1] a wheel used leaves (0: none)."""
    if evidence >= SNOW_MAX:
        return REFERENCE_MU[ASPHALT]
    if evidence >= ICE_MAX:
        return REFERENCE_MU[SNOW]
    return 0.0


class FrictionFloor:
    """Per wheel, the friction used over the last second of braking, and the floor it puts under mu."""

    def __init__(self, sample_time: float, buffer_length: int) -> None:
        """``sample_time`` [s] of the grid and ``buffer_length`` [samples] of the buffer means."""
        self.block_samples = block_samples(sample_time)
        self.settle_samples = int(buffer_length)
        self.evidence = [0.0] * (4 * BLOCKS)  # per wheel its BLOCKS block maxima, the newest first
        self.age = 0  # grid samples in the newest block
        self.settle = [0] * 4  # per wheel: grid samples left without evidence after a saturation
        self.armed = False  # a braking is in progress (the state is not the cleared one)

    def clear(self) -> None:
        """Forget every wheel's evidence (a braking ended)."""
        self.evidence = [0.0] * (4 * BLOCKS)
        self.age = 0
        self.settle = [0] * 4
        self.armed = False

    def apply(
        self, mu: list[float], braking: bool, features: list[list[float]], updated: list[bool]
    ) -> list[float]:
        """Take this grid sample's evidence (``features`` rows of the ``updated`` wheels) and return
        ``mu`` [fl, fr, rl, rr] raised to each wheel's floor. Outside braking: cleared, ``mu`` as is."""
        if not braking:
            if self.armed:
                self.clear()
            return mu
        self.armed = True
        self._age_blocks()
        published = list(mu)
        for wheel in range(4):
            base = BLOCKS * wheel
            if self.settle[wheel]:
                self.settle[wheel] -= 1
            if updated[wheel]:
                row = features[wheel]
                used = row[MU_USED]
                if row[BRAKE_NORM] - used > SATURATION_MARGIN:
                    self.evidence[base : base + BLOCKS] = [0.0] * BLOCKS
                    self.settle[wheel] = self.settle_samples
                elif not self.settle[wheel] and used > self.evidence[base]:
                    self.evidence[base] = used
            floor = floor_of(max(self.evidence[base : base + BLOCKS]))
            if floor > published[wheel]:
                published[wheel] = floor
        return published

    def _age_blocks(self) -> None:
        """One more grid sample: every ``block_samples`` the oldest block maxima give way to new ones."""
        self.age += 1
        if self.age < self.block_samples:
            return
        self.age = 0
        for base in range(0, 4 * BLOCKS, BLOCKS):
            self.evidence[base + 1 : base + BLOCKS] = self.evidence[base : base + BLOCKS - 1]
            self.evidence[base] = 0.0
