"""The paper's network (section 2.1.5): a sigmoid multilayer perceptron trained
by back-propagation with momentum on the squared error, compiled.

Structure: input -> 150 -> 100 -> 20 -> output, a sigmoid on every layer
(hidden and output; ``activation="tanh"`` for the hidden layers as an
option), so every output lies in (0, 1) like the env's action encodings
(``vector``: power, o2, o3; ``angle``: power, angle/2pi).

Training is the paper's rule, one sample at a time::

    E = 1/2 * sum_i (t_i - y_i)^2
    dw(t) = -eta * dE/dw + alpha * dw(t-1)

kept as a velocity ``v = alpha v + g``, ``w -= eta v`` (the same rule as
PyTorch's ``SGD(momentum=alpha, dampening=0)``). A step on a batch of
samples sums their squared errors (one update).

Why compiled, not PyTorch: the network is tiny and learns one sample at a
time, so a framework's per-call overhead (about a millisecond per update
through autograd and the optimiser) is the whole cost. Here the forward
pass, the backward pass and the update of one sample are one numba loop
over a flat float32 parameter vector (tens of microseconds), and a row's
output never depends on the batch it comes in. ``tests/test_agents.py``
checks the step against the rule written out in float64.

Defaults (documented in docs/players.md): ``learning_rate = 0.2`` and
``momentum = 0.6``, the low ends of the paper's ranges (eta 0.2-0.8,
alpha 0.6-1). Per-sample updates with momentum ``alpha`` take an effective
step ``eta / (1 - alpha)``: 0.5 at the defaults, 4 at (0.8, 0.8), unbounded
at alpha = 1; the stable end is the default; any value in the ranges can be set.

Weights: Glorot-uniform (+-sqrt(6 / (fan_in + fan_out))), biases 0, and the
inputs centred as ``2 x - 1`` (``init="glorot"``, ``center_inputs=True``);
``init="torch"`` is PyTorch's nn.Linear default (uniform +-1/sqrt(fan_in) for
weights and biases), under which the network learned nothing in the
measurements of docs/players.md. Weights are drawn from a generator seeded
by ``seed``, so two networks built with the same config are equal.

The input size follows from the observation encoding (75 for ``tuples``,
48 for ``positions``, 128*256 for ``gray``, 128*256*3 for ``bgr``); image
inputs (uint8) are scaled to [0, 1] before they reach the first layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ...runs.checkpoint import read_weights, weights_path
from ..config import ACTIVATIONS, PAPER_HIDDEN, NetworkConfig

__all__ = ["NetworkConfig", "Learner", "PAPER_HIDDEN", "ACTIVATIONS", "as_input", "load_weights"]

_SIGMOID, _TANH = 0, 1


def as_input(obs: np.ndarray, input_size: int) -> np.ndarray:
    """A batch of observations as a float32 (B, input_size) array: flattened,
    uint8 images scaled to [0, 1]."""
    a = np.asarray(obs)
    if a.size % input_size != 0:
        raise ValueError(f"observation of {a.size} values does not fit a network with {input_size} inputs")
    x = np.ascontiguousarray(a.reshape(-1, input_size), dtype=np.float32)
    if a.dtype == np.uint8:
        x = x * np.float32(1.0 / 255.0)
    return x


@njit(cache=True, inline="always")
def _act(z, kind):
    if kind == _TANH:
        return np.tanh(z)
    return np.float32(1.0) / (np.float32(1.0) + np.exp(-z))


@njit(cache=True, inline="always")
def _act_slope(a, kind):
    """d act / dz written in the activation's output a."""
    if kind == _TANH:
        return np.float32(1.0) - a * a
    return a * (np.float32(1.0) - a)


@njit(cache=True, inline="always")
def _dot(a, i0, b, j0, n):
    """sum a[i0 + k] * b[j0 + k], in four running sums added in a fixed order:
    the same result on any machine (no fast-math reassociation), and four
    independent chains instead of one long one."""
    s0 = s1 = s2 = s3 = np.float32(0.0)
    k = 0
    while k + 4 <= n:
        s0 += a[i0 + k] * b[j0 + k]
        s1 += a[i0 + k + 1] * b[j0 + k + 1]
        s2 += a[i0 + k + 2] * b[j0 + k + 2]
        s3 += a[i0 + k + 3] * b[j0 + k + 3]
        k += 4
    t = (s0 + s1) + (s2 + s3)
    while k < n:
        t += a[i0 + k] * b[j0 + k]
        k += 1
    return t


@njit(cache=True)
def _forward_one(params, sizes, w_off, b_off, a_off, x, center, hidden_kind, acts):
    """One sample through the network; every layer's output into ``acts`` (flat, at ``a_off``)."""
    n_in = sizes[0]
    for i in range(n_in):
        acts[i] = np.float32(2.0) * x[i] - np.float32(1.0) if center else x[i]
    L = sizes.shape[0] - 1
    for layer in range(L):
        n_prev, n = sizes[layer], sizes[layer + 1]
        kind = _SIGMOID if layer == L - 1 else hidden_kind
        src, dst, wo, bo = a_off[layer], a_off[layer + 1], w_off[layer], b_off[layer]
        for j in range(n):
            acts[dst + j] = _act(params[bo + j] + _dot(params, wo + j * n_prev, acts, src, n_prev), kind)


@njit(cache=True)
def _predict(params, sizes, w_off, b_off, a_off, X, center, hidden_kind, out):
    acts = np.empty(a_off[-1], dtype=np.float32)
    L = sizes.shape[0] - 1
    for r in range(X.shape[0]):
        _forward_one(params, sizes, w_off, b_off, a_off, X[r], center, hidden_kind, acts)
        for k in range(sizes[L]):
            out[r, k] = acts[a_off[L] + k]


@njit(cache=True)
def _step(params, velocity, sizes, w_off, b_off, a_off, X, T, center, hidden_kind, lr, momentum):
    """One update on the samples (X, T): the gradient g of 1/2 sum (y - t)^2
    summed over them, v = momentum v + g, w -= lr v. Returns the loss before.
    The gradient is added into v as it is found (v is first scaled by the
    momentum), and the weights move only at the end, after every sample."""
    acts = np.empty(a_off[-1], dtype=np.float32)
    delta = np.empty(a_off[-1], dtype=np.float32)
    L = sizes.shape[0] - 1
    for p in range(params.shape[0]):
        velocity[p] *= momentum
    loss = 0.0
    for r in range(X.shape[0]):
        _forward_one(params, sizes, w_off, b_off, a_off, X[r], center, hidden_kind, acts)
        top = a_off[L]
        for k in range(sizes[L]):
            y = acts[top + k]
            e = y - T[r, k]
            loss += 0.5 * float(e) * float(e)
            delta[top + k] = e * _act_slope(y, _SIGMOID)
        for layer in range(L - 1, -1, -1):
            n_prev, n = sizes[layer], sizes[layer + 1]
            src, dst, wo, bo = a_off[layer], a_off[layer + 1], w_off[layer], b_off[layer]
            back = layer > 0
            if back:
                for i in range(n_prev):
                    delta[src + i] = 0.0
            for j in range(n):
                d = delta[dst + j]
                velocity[bo + j] += d
                row = wo + j * n_prev
                for i in range(n_prev):
                    velocity[row + i] += d * acts[src + i]
                if back:
                    for i in range(n_prev):
                        delta[src + i] += params[row + i] * d
            if back:
                for i in range(n_prev):
                    delta[src + i] *= _act_slope(acts[src + i], hidden_kind)
    for p in range(params.shape[0]):
        params[p] -= lr * velocity[p]
    return loss


@dataclass
class Learner:
    """The network and its momentum: forward passes and the paper's
    back-propagation step. ``updates`` counts steps taken. The parameters live
    in one flat float32 vector; ``tensors()`` names them as checkpoints and
    weights files store them (``model.layers.K.weight`` (out, in), ``...bias``,
    and ``momentum.layers.K.*`` for the velocity)."""

    config: NetworkConfig
    updates: int = 0
    params: np.ndarray = field(init=False, repr=False)
    velocity: np.ndarray = field(init=False, repr=False)
    # a multiplier of the learning rate, set at run time (not saved): online learning's conservative steps
    # (``online.OnlineLearning``); 1 in training
    step_scale = 1.0

    def __post_init__(self) -> None:
        c = self.config
        self.sizes = np.array(c.sizes, dtype=np.int64)
        n = self.sizes
        w_sizes = n[1:] * n[:-1]
        self.w_off = np.zeros(len(n) - 1, dtype=np.int64)
        self.b_off = np.zeros(len(n) - 1, dtype=np.int64)
        o = 0
        for k in range(len(n) - 1):
            self.w_off[k] = o
            o += int(w_sizes[k])
            self.b_off[k] = o
            o += int(n[k + 1])
        self.a_off = np.concatenate([[0], np.cumsum(n)]).astype(np.int64)
        self.params = np.zeros(o, dtype=np.float32)
        self.velocity = np.zeros(o, dtype=np.float32)
        self._hidden = _TANH if c.activation == "tanh" else _SIGMOID
        self._init(c.seed)

    def _init(self, seed: int) -> None:
        rng = np.random.default_rng([int(seed), 0x1417])
        for k, (w, b) in enumerate(self._views()):
            fan_out, fan_in = w.shape
            if self.config.init == "glorot":
                bound = math.sqrt(6.0 / (fan_in + fan_out))
                w[...] = rng.uniform(-bound, bound, w.shape)
                b[...] = 0.0
            else:
                bound = 1.0 / math.sqrt(fan_in)
                w[...] = rng.uniform(-bound, bound, w.shape)
                b[...] = rng.uniform(-bound, bound, b.shape)

    def _views(self, vec: np.ndarray | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
        """(weight (out, in), bias (out,)) views into ``vec`` (default the parameters), layer by layer."""
        vec = self.params if vec is None else vec
        n = self.sizes
        return [(vec[self.w_off[k]:self.w_off[k] + n[k + 1] * n[k]].reshape(n[k + 1], n[k]),
                 vec[self.b_off[k]:self.b_off[k] + n[k + 1]]) for k in range(len(n) - 1)]

    def predict(self, obs: np.ndarray) -> np.ndarray:
        """Network outputs for a batch of observations, (B, output_size) float64;
        row by row, so a row's output never depends on its batch."""
        x = as_input(obs, self.config.input_size)
        out = np.empty((x.shape[0], self.config.output_size), dtype=np.float32)
        _predict(self.params, self.sizes, self.w_off, self.b_off, self.a_off, x, self.config.center_inputs,
                 self._hidden, out)
        return out.astype(np.float64)

    predict_rows = predict  # (every prediction is row by row)

    def step(self, obs: np.ndarray, target: np.ndarray) -> float:
        """One back-propagation step on (obs, target) -- one sample, or a batch
        whose squared errors are summed -- and the squared error 1/2 sum (t - y)^2
        before the step."""
        x = as_input(obs, self.config.input_size)
        t = np.ascontiguousarray(np.asarray(target, dtype=np.float32).reshape(x.shape[0], self.config.output_size))
        loss = _step(self.params, self.velocity, self.sizes, self.w_off, self.b_off, self.a_off, x, t,
                     self.config.center_inputs, self._hidden, np.float32(self.config.learning_rate * self.step_scale),
                     np.float32(self.config.momentum))
        self.updates += 1
        return float(loss)

    # state for checkpoints: parameters and momentum as named arrays
    def tensors(self) -> dict[str, np.ndarray]:
        out = {}
        for prefix, vec in (("model", self.params), ("momentum", self.velocity)):
            for k, (w, b) in enumerate(self._views(vec)):
                out[f"{prefix}.layers.{k}.weight"] = w.copy()
                out[f"{prefix}.layers.{k}.bias"] = b.copy()
        return out

    def load_tensors(self, tensors: dict[str, np.ndarray], *, source: str = "weights") -> None:
        """Restore parameters (``model.*``) and, when present, momentum (``momentum.*``);
        ValueError (one sentence) when names or shapes differ."""
        for prefix, vec, required in (("model", self.params, True), ("momentum", self.velocity, False)):
            views = self._views(vec)
            named = {f"{prefix}.layers.{k}.{part}": arr for k, (w, b) in enumerate(views)
                     for part, arr in (("weight", w), ("bias", b))}
            if not required and not any(key in tensors for key in named):
                vec[...] = 0.0
                continue
            for key, arr in named.items():
                if key not in tensors:
                    raise ValueError(f"{source} has no tensor {key!r}: it was not written for this network")
                got = np.asarray(tensors[key])
                if tuple(got.shape) != arr.shape:
                    raise ValueError(f"{source} tensor {key!r} has shape {tuple(got.shape)}, "
                                     f"the network needs {arr.shape}")
            for key, arr in named.items():
                arr[...] = np.asarray(tensors[key], dtype=np.float32)

    @classmethod
    def from_weights(cls, arrays: dict, info: dict, where: str) -> "Learner":
        """The network a weights file's tensors and config (``info["network"]``) hold;
        ValueError (one sentence naming ``where``) if they are not one."""
        try:
            net_cfg = NetworkConfig.from_dict(info["network"], where=where)
        except (KeyError, TypeError) as exc:
            raise ValueError(f"{where} has an invalid network config ({exc})") from None
        learner = cls(net_cfg)
        learner.load_tensors(arrays, source=where)
        return learner


def load_weights(path) -> tuple[Learner, dict]:
    """(Learner, config) of the paper's network from a weights file or a run folder; ValueError if it is not one."""
    arrays, info = read_weights(path)
    return Learner.from_weights(arrays, info, f"weights file {weights_path(path)}"), info
