"""The paper's network (section 2.1.5): a sigmoid multilayer perceptron trained
by back-propagation with momentum on the squared error.

Structure: input -> 150 -> 100 -> 20 -> output, a sigmoid on every layer
(hidden and output), so every output lies in (0, 1) like the env's action
encodings (``vector``: power, o2, o3; ``angle``: power, angle/2pi).

Training is the paper's rule, one sample at a time::

    E = 1/2 * sum_i (t_i - y_i)^2
    dw(t) = -eta * dE/dw + alpha * dw(t-1)

which is PyTorch's ``SGD(lr=eta, momentum=alpha, dampening=0)`` (its velocity
``v = alpha v + g`` and step ``w -= eta v`` give exactly ``dw = -eta g + alpha dw``).

Defaults (documented in docs/players.md): ``learning_rate = 0.2`` and
``momentum = 0.6``, the low ends of the paper's ranges (eta 0.2-0.8,
alpha 0.6-1). Per-sample updates with momentum ``alpha`` take an effective
step ``eta / (1 - alpha)``: 0.5 at the defaults, 4 at (0.8, 0.8), unbounded
at alpha = 1; the stable end is the default (docs/players.md); any value in
the ranges can be set.

Weights: Glorot-uniform (+-sqrt(6 / (fan_in + fan_out))), biases 0, and the
inputs centred as ``2 x - 1`` (``init="glorot"``, ``center_inputs=True``);
``init="torch"`` gives PyTorch's nn.Linear default, under which the network
learned nothing in the measurements of docs/players.md. Weights are drawn from
a private generator seeded by ``seed`` (the global torch RNG is untouched),
so two networks built with the same config are equal.

The input size follows from the observation encoding (75 for ``tuples``,
48 for ``positions``, 128*256 for ``gray``, 128*256*3 for ``bgr``); image
inputs (uint8) are scaled to [0, 1] before they reach the first layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from .config import ACTIVATIONS, PAPER_HIDDEN, NetworkConfig

__all__ = ["NetworkConfig", "MLP", "Learner", "PAPER_HIDDEN", "ACTIVATIONS"]


class MLP(nn.Module):
    """Fully connected feed-forward network: the configured activation after
    every hidden layer, a sigmoid after the output layer."""

    def __init__(self, config: NetworkConfig):
        super().__init__()
        self.config = config
        sizes = config.sizes
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        self.center = bool(config.center_inputs)
        self.hidden_activation = torch.tanh if config.activation == "tanh" else torch.sigmoid
        self.reset_parameters(config.seed)

    def reset_parameters(self, seed: int) -> None:
        gen = torch.Generator().manual_seed(int(seed))
        with torch.no_grad():
            for layer in self.layers:
                if self.config.init == "glorot":
                    bound = math.sqrt(6.0 / (layer.in_features + layer.out_features))
                    layer.weight.copy_(torch.rand(layer.weight.shape, generator=gen) * 2 * bound - bound)
                    layer.bias.zero_()
                else:
                    bound = 1.0 / math.sqrt(layer.in_features)
                    layer.weight.copy_(torch.rand(layer.weight.shape, generator=gen) * 2 * bound - bound)
                    layer.bias.copy_(torch.rand(layer.bias.shape, generator=gen) * 2 * bound - bound)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.center:
            x = 2.0 * x - 1.0
        for layer in self.layers[:-1]:
            x = self.hidden_activation(layer(x))
        return torch.sigmoid(self.layers[-1](x))


def as_input(obs: np.ndarray, input_size: int) -> torch.Tensor:
    """A batch of observations as a float32 (B, input_size) tensor: flattened,
    uint8 images scaled to [0, 1]."""
    a = np.asarray(obs)
    scale = 1.0 / 255.0 if a.dtype == np.uint8 else None
    a = a.reshape(-1, input_size) if a.size % input_size == 0 else None  # type: ignore[assignment]
    if a is None:
        raise ValueError(f"observation of {np.asarray(obs).size} values does not fit a network with "
                         f"{input_size} inputs")
    t = torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))
    if scale is not None:
        t = t * scale
    return t


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return np.float32(1.0) / (np.float32(1.0) + np.exp(-x))


@dataclass
class Learner:
    """The network and its optimiser: forward passes and the paper's per-sample
    back-propagation step. ``updates`` counts SGD steps taken."""

    config: NetworkConfig
    model: MLP = field(init=False)
    optimizer: torch.optim.SGD = field(init=False)
    updates: int = 0

    def __post_init__(self) -> None:
        self.model = MLP(self.config)
        self.optimizer = torch.optim.SGD(self.model.parameters(), lr=self.config.learning_rate,
                                         momentum=self.config.momentum, dampening=0.0, foreach=True)

    def predict(self, obs: np.ndarray) -> np.ndarray:
        """Network outputs for a batch of observations, (B, output_size) float64."""
        with torch.no_grad():
            return self.model(as_input(obs, self.config.input_size)).double().numpy()

    def predict_rows(self, obs: np.ndarray) -> np.ndarray:
        """Network outputs one row at a time (numpy, float32; (B, output_size)
        float64): a row's output never depends on the batch it comes in, which a
        batched matrix product does not promise (its rounding changes with the
        batch size). Players that play, not learn, use it (``NetworkPlayer``)."""
        x = as_input(obs, self.config.input_size).numpy()
        if self.config.center_inputs:
            x = np.float32(2.0) * x - np.float32(1.0)
        layers = [(l.weight.detach().numpy(), l.bias.detach().numpy()) for l in self.model.layers]
        hidden = np.tanh if self.config.activation == "tanh" else _sigmoid
        out = np.empty((x.shape[0], self.config.output_size))
        for i in range(x.shape[0]):
            h = x[i]
            for k, (w, b) in enumerate(layers):
                h = w @ h + b
                h = _sigmoid(h) if k == len(layers) - 1 else hidden(h)
            out[i] = h
        return out

    def step(self, obs: np.ndarray, target: np.ndarray) -> float:
        """One back-propagation step on (obs, target) -- one sample, or a batch
        whose squared errors are summed -- and the squared error 1/2 sum (t - y)^2
        before the step."""
        x = as_input(obs, self.config.input_size)
        t = torch.as_tensor(np.asarray(target, dtype=np.float32).reshape(x.shape[0], self.config.output_size))
        self.optimizer.zero_grad(set_to_none=True)
        loss = 0.5 * ((self.model(x) - t) ** 2).sum()
        loss.backward()
        self.optimizer.step()
        self.updates += 1
        return float(loss.detach())

    # state for checkpoints: parameters and momentum buffers as named tensors
    def tensors(self) -> dict[str, torch.Tensor]:
        out = {f"model.{k}": v.detach().clone().contiguous() for k, v in self.model.state_dict().items()}
        names = dict(self.model.named_parameters())
        for name, p in names.items():
            buf = self.optimizer.state.get(p, {}).get("momentum_buffer")
            if buf is not None:
                out[f"momentum.{name}"] = buf.detach().clone().contiguous()
        return out

    def load_tensors(self, tensors: dict[str, torch.Tensor], *, source: str = "weights") -> None:
        """Restore parameters (``model.*``) and, when present, momentum buffers
        (``momentum.*``); ValueError (one sentence) when names or shapes differ."""
        sd = self.model.state_dict()
        for k, v in sd.items():
            key = f"model.{k}"
            if key not in tensors:
                raise ValueError(f"{source} has no tensor {key!r}: it was not written for this network")
            if tuple(tensors[key].shape) != tuple(v.shape):
                raise ValueError(f"{source} tensor {key!r} has shape {tuple(tensors[key].shape)}, "
                                 f"the network needs {tuple(v.shape)}")
        with torch.no_grad():
            for k, v in sd.items():
                v.copy_(tensors[f"model.{k}"].to(v.dtype))
        for name, p in self.model.named_parameters():
            key = f"momentum.{name}"
            if key in tensors:
                if tuple(tensors[key].shape) != tuple(p.shape):
                    raise ValueError(f"{source} tensor {key!r} has shape {tuple(tensors[key].shape)}, "
                                     f"the network needs {tuple(p.shape)}")
                self.optimizer.state[p]["momentum_buffer"] = tensors[key].to(p.dtype).clone()
