"""Write the PLACEHOLDER weight files and model card shipped until trained weights exist.

    python -m roadmu.estimator.make_placeholder_weights

The network is hand-made, not trained: its first hidden neuron carries the normalised mean
deceleration, the other layers pass it on in tanh's linear range (|argument| <= 0.05, error < 0.1 %)
and the output neuron scales it back, so ``mu_hat ~= -dVx / g`` clipped to [0, 1.2]: the
*utilised* friction of the braking, a lower bound of the peak friction that only reaches it when a
wheel brakes at the limit (ABS). All other weights are zero, so the three input sets give the same
estimate. The training issue replaces these files (same format, see network.py) and the card.

This script also documents the weight-file format by code: the normalisation maxima below are the
only place they are defined; the FMU reads them from the files.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np

from .features import FEATURE_NAMES, FEATURE_UNITS
from .network import HIDDEN, WEIGHTS_DIR, save_weights, weights_path

G = 9.80665  # m/s2
# Normalisation maxima of eq. 5's paragraph, in the feature units (V_max, dV_max, slip, m_max, P_max, dP_max).
FEATURE_MAX = np.array([50.0, 15.0, 1.0, 3000.0, 200.0, 2000.0])
OUTPUT_RANGE = np.array([0.0, 1.2])
GAIN = 0.05  # keeps every tanh argument within [-0.05, 0.05] for |dVx| <= dV_max


def placeholder_arrays(input_set: int) -> dict[str, np.ndarray]:
    """Weights of the hand-made ``mu_hat = -dVx / g`` network for the ``input_set``-input classifier."""
    n = input_set
    w1 = np.zeros((HIDDEN, n))
    w1[0, FEATURE_NAMES.index("dVx")] = -GAIN
    w2 = np.zeros((HIDDEN, HIDDEN))
    w2[0, 0] = 1.0
    w3 = w2.copy()
    w4 = np.zeros((1, HIDDEN))
    w4[0, 0] = FEATURE_MAX[1] / (GAIN * G)
    return {
        "W1": w1, "b1": np.zeros(HIDDEN), "W2": w2, "b2": np.zeros(HIDDEN),
        "W3": w3, "b3": np.zeros(HIDDEN), "W4": w4, "b4": np.zeros(1),
        "feature_names": np.array(FEATURE_NAMES[:n]),
        "feature_max": FEATURE_MAX[:n].copy(),
        "output_range": OUTPUT_RANGE.copy(),
        "input_set": np.array(n),
    }  # fmt: skip


def main() -> None:
    files = {}
    for input_set in (4, 5, 6):
        path = weights_path(input_set)
        data = save_weights(path, placeholder_arrays(input_set))
        files[path.name] = {
            "input_set": input_set,
            "features": list(FEATURE_NAMES[:input_set]),
            "feature_units": list(FEATURE_UNITS[:input_set]),
            "shared_across_wheels": True,
            "sha256": hashlib.sha256(data).hexdigest(),
        }
        print(f"wrote {path}")
    card = {
        "status": "placeholder",
        "summary": "PLACEHOLDER weights, not trained: mu_hat = -dVx / g (utilised friction, a lower bound "
        "of the peak friction), clipped to [0, 1.2]. Replace by trained weights (training issue).",
        "method": "hand-made by fmu_src/estimator/make_placeholder_weights.py",
        "network": f"eq. 5: 3 hidden layers of {HIDDEN} tanh neurons + 1 linear output (40 neurons)",
        "training_data": "none",
        "accuracy": None,
        "files": files,
    }
    card_path = WEIGHTS_DIR / "model_card.json"
    card_path.write_text(json.dumps(card, indent=2, sort_keys=True) + "\n")
    print(f"wrote {card_path}")


if __name__ == "__main__":
    main()
