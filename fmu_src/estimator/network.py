"""Eq. 5 of the paper: the 4-layer ANN classifier, in numpy, batched over the four wheels.

    mu_hat = f4(W4 f3(W3 f2(W2 f1(W1 x + b1) + b2) + b3) + b4)

Three hidden layers of ``HIDDEN`` = 13 tanh neurons and one linear output neuron: 40 neurons, the
size the paper chose (Fig. 5). The hidden layers are equally wide because eq. 5 makes W2 and W3
square (m x m). The input ``x`` is the feature vector divided element-wise by its normalisation
maxima (eq. 5's paragraph: V_max, dV_max, 1 for the slip ratio, m_max, P_max, dP_max).

A weight file (``weights/input_set_<n>.npz``) holds everything the network needs, nothing lives in
code: ``W1`` [K, 13, n], ``b1`` [K, 13], ``W2``/``W3`` [K, 13, 13], ``b2``/``b3`` [K, 13], ``W4``
[K, 1, 13], ``b4`` [K, 1], ``feature_names`` [n] (str), ``feature_max`` [n] (the maxima, in the
feature units of features.py), ``output_range`` [2] (the estimate is clipped to it) and
``input_set`` (n). K is 1 for one set of weights shared by the four wheels or 4 for one set per
wheel (fl, fr, rl, rr). :func:`save_weights` writes such a file byte-reproducibly.
"""

from __future__ import annotations

import io
import struct
import zipfile
from pathlib import Path

import numpy as np

HIDDEN = 13
# One sample (Network.one): each wheel's layer padded to this many entries in a block-diagonal
# matrix, so that the four wheels' rows meet the same summation pattern in the matrix-vector product
# and equal wheels with equal inputs give bit-equal estimates.
_BLOCK = 16


def layer_shapes(n_inputs: int) -> dict[str, tuple[int, ...]]:
    """The shape of every weight (W1..W4) and bias (b1..b4) of an eq. 5 network with ``n_inputs`` features."""
    return {
        "W1": (HIDDEN, n_inputs),
        "b1": (HIDDEN,),
        "W2": (HIDDEN, HIDDEN),
        "b2": (HIDDEN,),
        "W3": (HIDDEN, HIDDEN),
        "b3": (HIDDEN,),
        "W4": (1, HIDDEN),
        "b4": (1,),
    }


WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"
_ARRAYS = ("W1", "b1", "W2", "b2", "W3", "b3", "W4", "b4", "feature_names", "feature_max", "output_range")
_ZIP_DATE = (2026, 1, 1, 0, 0, 0)


def weights_path(input_set: int, directory: str | Path = WEIGHTS_DIR) -> Path:
    """The weight file of the paper's ``input_set``-input classifier (4, 5 or 6) in ``directory``."""
    return Path(directory) / f"input_set_{int(input_set)}.npz"


class Network:
    """The eq. 5 MLP with its normalisation; call it with raw features [4, n], get mu [4]."""

    def __init__(self, arrays: dict[str, np.ndarray]) -> None:
        missing = [name for name in _ARRAYS if name not in arrays]
        if missing:
            raise ValueError(f"weights lack {', '.join(missing)}")
        self.feature_names = tuple(str(name) for name in arrays["feature_names"])
        n = len(self.feature_names)
        self.input_set = int(arrays.get("input_set", n))
        self.feature_max = np.asarray(arrays["feature_max"], dtype=float).reshape(n)
        if not np.all(self.feature_max > 0):
            raise ValueError("feature_max must be > 0")
        self.output_range = tuple(float(v) for v in np.asarray(arrays["output_range"]).reshape(2))
        expected = layer_shapes(n)
        layers = {}
        for name, shape in expected.items():
            array = np.asarray(arrays[name], dtype=float)
            if array.shape == shape:
                array = array[None]
            if array.shape[1:] != shape or array.shape[0] not in (1, 4):
                raise ValueError(f"{name} has shape {array.shape}, expected {shape} or (1|4, *{shape})")
            layers[name] = array
        self.per_wheel = any(array.shape[0] == 4 for array in layers.values())
        if self.per_wheel:
            # [4, m, n] weights: ``W @ x[..., None]`` runs the four wheels' networks in one matmul.
            self._weights = [
                np.broadcast_to(layers[k], (4, *layers[k].shape[1:])) for k in ("W1", "W2", "W3", "W4")
            ]
            self._biases = [layers[k] for k in ("b1", "b2", "b3", "b4")]
            self._bias_columns = [bias[..., None] for bias in self._biases[:3]]
        else:
            # Shared weights: the wheels are the rows of one [4, n] @ [n, m] matmul per layer.
            self._weights = [np.ascontiguousarray(layers[k][0].T) for k in ("W1", "W2", "W3", "W4")]
            self._biases = [layers[k][0] for k in ("b1", "b2", "b3", "b4")]
        self._one = _OneSample(layers, self.feature_max)

    @classmethod
    def load(cls, path: str | Path) -> Network:
        with np.load(path, allow_pickle=False) as data:
            return cls({name: data[name] for name in data.files})

    def __call__(self, features: np.ndarray) -> np.ndarray:
        """mu_hat [..., 4] for the raw (unnormalised) features [..., 4, n] of the four wheels.

        The FMU calls it with one sample [4, n]; training validation with many samples [B, 4, n].
        """
        h = features / self.feature_max
        (w1, w2, w3, w4), (b1, b2, b3, b4) = self._weights, self._biases
        if self.per_wheel:
            # Column vectors [..., 4, m, 1] throughout (biases as columns too): one view less per layer.
            c1, c2, c3 = self._bias_columns
            h = np.tanh(w1 @ h[..., None] + c1)
            h = np.tanh(w2 @ h + c2)
            h = np.tanh(w3 @ h + c3)
            mu = (w4 @ h)[..., 0, 0] + b4[..., 0]
        else:
            h = np.tanh(h @ w1 + b1)
            h = np.tanh(h @ w2 + b2)
            h = np.tanh(h @ w3 + b3)
            mu = (h @ w4)[..., 0] + b4[0]
        low, high = self.output_range
        return np.minimum(np.maximum(mu, low), high)

    def one(self, features) -> list[float]:
        """mu_hat [1] of the four wheels for the raw features [4, >= n] (an array or plain rows) of
        one sample (columns past n are ignored), clipped to ``output_range``, as a list: what :meth:`__call__` gives within a
        few ulp, in nine numpy calls, for finite features. A NaN feature of one wheel makes all four NaN here
        (the block-diagonal products multiply it by the other wheels' zero weights), where :meth:`__call__`
        gives NaN for that wheel only; the FMU's input guard never passes a non-finite feature."""
        low, high = self.output_range
        mus = self._one(features)
        if low <= min(mus) and max(mus) <= high:  # all inside (min, max skip a NaN not first): as is
            return mus
        # np.minimum(np.maximum(mu, low), high) as conditional expressions (NaN stays NaN)
        return [low if mu < low else high if mu > high else mu for mu in mus]


class _OneSample:
    """Eq. 5 for one sample of the four wheels: block-diagonal layers with the bias as last column.

    Each layer is one matrix-vector product into a preallocated buffer whose last entry stays 1 (the
    bias input of the next layer), then tanh in place; the normalisation is folded into the first
    layer's weights (W1 / feature_max), so the raw features are copied in as they are: 1 copy, 4
    products and 3 tanh instead of some 15 numpy calls on [4, 13, 1] stacks. The rounding differs
    from :meth:`Network.__call__` (the bias is summed with the products, the maxima divide the
    weights), so results may differ in the last bits; zero padding adds exact zeros.
    """

    def __init__(self, layers: dict[str, np.ndarray], feature_max: np.ndarray) -> None:
        n = feature_max.shape[0]
        if max(n, HIDDEN) > _BLOCK:
            raise ValueError(f"{n} features or {HIDDEN} neurons do not fit blocks of {_BLOCK}")
        self.n = n
        widths = (_BLOCK, _BLOCK, _BLOCK, 1)  # outputs per wheel of layers 1-4
        self.matrices = []
        inputs = _BLOCK
        for index, width in enumerate(widths, start=1):
            weight = np.broadcast_to(layers[f"W{index}"], (4, *layers[f"W{index}"].shape[1:]))
            if index == 1:
                weight = weight / feature_max  # x / max enters as x, its weight divided instead
            bias = np.broadcast_to(layers[f"b{index}"], (4, layers[f"b{index}"].shape[-1]))
            matrix = np.zeros((4 * width, 4 * inputs + 1))
            rows, columns = weight.shape[1:]
            for wheel in range(4):
                matrix[wheel * width : wheel * width + rows, wheel * inputs : wheel * inputs + columns] = (
                    weight[wheel]
                )
                matrix[wheel * width : wheel * width + rows, -1] = bias[wheel]
            self.matrices.append(matrix)
        # Layer inputs: wheel blocks of _BLOCK entries and a trailing 1; views to write into.
        self.buffers = [np.zeros(4 * _BLOCK + 1) for _ in range(4)]
        for buffer in self.buffers:
            buffer[-1] = 1.0
        # The features enter their blocks by one struct pack of Python floats straight into the
        # buffer's bytes (the padding written as the zeros it holds): a third of the instructions of
        # numpy's assignment from nested lists.
        pad = f"{(_BLOCK - n) * self.buffers[0].itemsize}x"
        self._pack_features = struct.Struct(pad.join([f"{n}d"] * 4)).pack_into
        self._input_bytes = memoryview(self.buffers[0]).cast("B")
        self.hidden_views = [buffer[:-1] for buffer in self.buffers[1:]]
        self.output = np.zeros(4)

    def __call__(self, features) -> list[float]:
        n = self.n
        if len(features[0]) != n:
            features = [row[:n] for row in features]
        first, second, third, fourth = features
        self._pack_features(self._input_bytes, 0, *first, *second, *third, *fourth)
        buffers, matrices = self.buffers, self.matrices
        for layer, hidden in enumerate(self.hidden_views):
            matrices[layer].dot(buffers[layer], hidden)
            np.tanh(hidden, out=hidden)
        matrices[3].dot(buffers[3], self.output)
        return self.output.tolist()


def save_weights(path: str | Path, arrays: dict[str, np.ndarray]) -> bytes:
    """Write ``arrays`` as an ``.npz`` that is byte-identical for identical arrays; return its bytes.

    ``np.savez`` stamps the current time into the zip, which would change the file (and the FMU's
    content GUID) on every regeneration. The arrays are checked by building a :class:`Network`.
    """
    Network(arrays)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(arrays):
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, member.getvalue())
    data = buffer.getvalue()
    Path(path).write_bytes(data)
    return data
