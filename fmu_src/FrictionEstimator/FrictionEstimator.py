"""FrictionEstimator FMU: a thin pythonfmu facade over ``roadmu_estimator.estimator.FrictionEstimator``.

The variables are registered from ``interface.json`` (the build's copy of interface.toml) in file
order, so their value references are the ones of the generated modelDescription.xml. The inputs set
before ``do_step(t, h)`` are held over the step: every point of the estimator's sample grid in
[t, t + h) is processed with them (``FrictionEstimator.advance``), so any communication step gives
the estimate of a 1 ms run up to that hold; outputs hold the result of the last step.

pythonfmu 0.7.0 maps ``do_step``'s return value to fmi2OK (True) or fmi2Discard (False) only, so
implausible inputs cannot make fmi2DoStep return fmi2Warning. They are reported instead by a log
message with status fmi2Warning (category logStatusWarning; the importer must turn logging on) and
by the ``input_fault`` / ``input_fault_code`` outputs; the step itself returns fmi2OK.

Call rules: the FMU's binary is a C guard in front of pythonfmu's (roadmu/fmi/pythonfmu_guard.py) that
refuses a call in the wrong state, h <= 0, a fixed parameter after initialisation and the like with
fmi2Error before it reaches Python, and answers a Python exception with fmi2Error. Behind it,
roadmu_fmi2_rules.RuledSlave (shared with EmptyPython) keeps the checks a bare pythonfmu binary
allows. The readme beside this file has both.

Registration, call rules and FMU state: roadmu_fmi2_rules.estimator_facade, shared with
FrictionEstimatorModelBased (one interface, one facade).
"""

import os

from roadmu_estimator.estimator import EstimatorParams
from roadmu_estimator.estimator import FrictionEstimator as Estimator
from roadmu_fmi2_rules.estimator_facade import EstimatorFacade


class FrictionEstimator(EstimatorFacade):
    def make_estimator(self, parameters):
        # An invalid parameter raises here, which fails fmi2ExitInitializationMode with the message.
        # The weights come from this instance's resources: the roadmu_estimator module may be the
        # copy another FMU instance loaded first (pythonfmu FMUs share the host's sys.modules), whose
        # folder may be gone.
        weights = os.path.join(self.resources, "roadmu_estimator", "weights")
        return Estimator(EstimatorParams(**parameters), weights_dir=weights)

    def advance(self, estimator, current_time, step_size, u):
        # The facade's do_step has asked estimator.between_grid_points already.
        estimator.advance_over_grid(current_time, step_size, u[0], u[1:5], u[5:9], u[9])
