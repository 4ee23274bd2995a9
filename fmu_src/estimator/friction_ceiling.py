"""Input set 7's friction ceiling: an axle whose wheels slip far while using little friction is on ice.

The friction floor's mirror image (friction_floor.py). At a slip relative to free rolling of
``SLIP_SATURATED`` (15 %) every trained tyre law transmits at least 0.24 of the load on snow and 0.74
on asphalt, and at most 0.1 on ice (the steady curves of VehicleDynamics' tyre models 0, 1 and 3 over
the fleet's stiffness and shape scales 0.6-1.6 and 0.85-1.15; the softest Magic Formula snow tyre
gives the 0.24). So a wheel that slips that far while it transmits less than the ice band's friction
(``mu_used`` < 0.2, the first ``road_class`` boundary) is on ice, whatever its tyre: the published
estimate is then at most ice's reference value (:data:`.road_class.REFERENCE_MU`). Below saturation
the network cannot tell a stiff tyre on ice from a tyre on asphalt: a wheel that the ABS lets roll
again between its cycles, or the first samples of a wheel that has just met ice, look like light
braking on a good road.

Evidence must be both wheels' and last:

- a wheel's evidence counts once it and the other wheel of its axle both show it on ``buffer_length``
  refreshed samples of the wheel in a row. One wheel alone is not enough: a car that yaws (the split
  road's spin, up to 1.5 rad/s on the dev part, with no steering) reads its outer wheels' slip from the
  body speed up to 0.3 too high while their tyres spend their friction sideways, so the outer wheels of
  a yawing car on asphalt look like wheels on ice. Both wheels of an axle slip alike on one road;
  on a yawing car one side reads too much slip and the other too little;
- it lasts about ``WINDOW`` [s] of the present braking (the floor's blocks: between
  ``WINDOW * (BLOCKS - 1) / BLOCKS`` and ``WINDOW``), and a braking's end clears it;
- it overrides the floor: a wheel that reaches ice after a road it used more friction on (a mu jump)
  is on ice now. Its floor is then not handed to the road memory either.

Decided on the foreign suite's dev part (prototyped offline on the shipped FMU's recorded estimates,
`roadmu.scoring` on the transformed mu_hat, then measured in the FMU; mean outliers normal / ABS / jump
/ split, `roadmu evaluate --suite foreign --part dev`): without a ceiling 30.2 / 1.6 / 7.0 / 1.8 %. Per
wheel, without the axle rule, every slip threshold (6-15 %) and persistence (1-10 samples) took the
jumps to 2.3-3.0 % and the splits to 18-21 % (the spinning car above). With the axle rule and a
persistence of 10 samples, thresholds of 6 / 10 / 15 % left the splits at 12.1 / 6.6 / 1.8 %; 15 % with a
persistence of 3 or 5 samples at 4.3 %. Shipped: 15 %, a buffer length, the only setting that left every
family as good or better; in the FMU 29.4 / 1.6 / 3.0 / 1.8 % (suv_3400's jump 18.0 -> 7.2, estate_2000's
6.1 -> 1.4; the Burckhardt ice_30 runs by 4-8 points only: their front wheels' ABS cycles rarely overlap,
and the first seconds of light braking on a stiff ice tyre look like asphalt to any estimator). The same
runs at 3x / 5x / 8x sensor noise, -3 / +5 bar pressure offsets and -20 / +20 % pressure gain errors
(`roadmu sweep`): as good or better in every family at every level (jumps 11.7 -> 7.6 % at 3x noise,
53.8 -> 42.8 % at +5 bar). Constants are the project's choice; the paper estimates each wheel from its
features alone. A ceiling for ice only: a slipping wheel on snow uses 0.25-0.35, and the ABS runs on
snow read 1.6 % without one.
"""

from __future__ import annotations

from .features import FEATURE_NAMES
from .friction_floor import BLOCKS, MU_USED, age_blocks, block_samples
from .road_class import ICE, ICE_MAX, REFERENCE_MU

SLIP_SATURATED = 0.15  # 1, slip relative to free rolling at and beyond which a tyre is at or past its peak
SLIP_ADAPTED = FEATURE_NAMES.index("slip_adapted")
AXLE_MATE = (1, 0, 3, 2)  # fl <-> fr, rl <-> rr
CEILING = REFERENCE_MU[ICE]
STATE_FIELDS = ("evidence", "age", "runs", "slipping", "armed")


class FrictionCeiling:
    """Per wheel, whether its axle slipped far at little used friction in the last second of braking."""

    def __init__(self, sample_time: float, buffer_length: int) -> None:
        """``sample_time`` [s] of the grid and ``buffer_length`` [samples]: the persistence."""
        self.block_samples = block_samples(sample_time)
        self.hold_samples = int(buffer_length)
        self.evidence = [False] * (4 * BLOCKS)  # per wheel: evidence in each block, the newest first
        self.age = 0  # grid samples in the newest block
        self.runs = [0] * 4  # per wheel: refreshed samples in a row with its axle slipping
        self.slipping = [False] * 4  # per wheel: its last refreshed sample slipped far at little friction
        self.armed = False  # a braking is in progress (the state is not the cleared one)
        self.capped = [False] * 4  # each wheel held at the ceiling at the last sample; not state

    def clear(self) -> None:
        """Forget every wheel's evidence (a braking ended)."""
        self.evidence = [False] * (4 * BLOCKS)
        self.age = 0
        self.runs = [0] * 4
        self.slipping = [False] * 4
        self.armed = False

    def apply(
        self, mu: list[float], braking: bool, features: list[list[float]], updated: list[bool]
    ) -> list[float]:
        """Take this grid sample's evidence (``features`` rows of the ``updated`` wheels) and return
        ``mu`` [fl, fr, rl, rr] lowered to the ceiling where a wheel has evidence (``capped`` says
        which). Outside braking: cleared, ``mu`` as is."""
        if not braking:
            if self.armed:
                self.clear()
            self.capped = [False] * 4
            return mu
        self.armed = True
        self.age = age_blocks(self.evidence, self.age, self.block_samples, False)
        slipping = self.slipping
        for wheel in range(4):
            if updated[wheel]:
                row = features[wheel]
                # bool(): numpy inputs give numpy booleans, which a state's JSON cannot hold
                slipping[wheel] = bool(row[SLIP_ADAPTED] >= SLIP_SATURATED and row[MU_USED] < ICE_MAX)
        if True in slipping:
            for wheel in range(4):
                if updated[wheel]:
                    self._take(wheel)
        elif False not in updated:  # the common case: no wheel slips far, every run ends
            self.runs = [0] * 4
        else:  # no wheel slips far: the run of every refreshed wheel ends
            runs = self.runs
            self.runs = [0 if updated[w] else runs[w] for w in range(4)]
        if True not in self.evidence:  # no evidence on any wheel: nothing to lower
            self.capped = [False] * 4
            return mu
        return self._lowered(mu)

    def uncapped(self, floors: list[float]) -> list[float]:
        """``floors`` [1] of the four wheels without those of the wheels held at the ceiling (0 there):
        a wheel on ice now hands no floor to the road memory. As is while no wheel is capped."""
        if True not in self.capped:
            return floors
        return [0.0 if capped else floor for floor, capped in zip(floors, self.capped, strict=True)]

    def _lowered(self, mu: list[float]) -> list[float]:
        """``mu`` lowered to the ceiling on the wheels with evidence in any block (``capped``)."""
        published = list(mu)
        for wheel in range(4):
            base = BLOCKS * wheel
            capped = self.capped[wheel] = True in self.evidence[base : base + BLOCKS]
            if capped and published[wheel] > CEILING:
                published[wheel] = CEILING
        return published

    def _take(self, wheel: int) -> None:
        """A refreshed sample of ``wheel``: evidence once it and its axle mate have slipped far at little
        friction on ``hold_samples`` of its refreshed samples in a row."""
        if self.slipping[wheel] and self.slipping[AXLE_MATE[wheel]]:
            self.runs[wheel] += 1
        else:
            self.runs[wheel] = 0
        if self.runs[wheel] >= self.hold_samples:
            self.evidence[BLOCKS * wheel] = True
