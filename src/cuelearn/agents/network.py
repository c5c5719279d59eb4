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
at alpha = 1. Imitating a fixed rule, the network learned about as fast
anywhere in the paper's ranges, so the stable end is the default; any value
in the ranges can be set.

Weights: Glorot-uniform (+-sqrt(6 / (fan_in + fan_out))), biases 0, and the
inputs centred as ``2 x - 1`` (``init="glorot"``, ``center_inputs=True``);
``init="torch"`` gives PyTorch's nn.Linear default. With PyTorch's default
and uncentred inputs the network made no progress on an imitation task in
20,000 samples; with these it did (docs/players.md). Weights are drawn from
a private generator seeded by ``seed`` (the global torch RNG is untouched),
so two networks built with the same config are equal.

The input size follows from the observation encoding (75 for ``tuples``,
48 for ``positions``, 128*256 for ``gray``, 128*256*3 for ``bgr``); image
inputs (uint8) are scaled to [0, 1] before they reach the first layer.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
import torch
from torch import nn

__all__ = ["NetworkConfig", "MLP", "Learner", "PAPER_HIDDEN", "DEFAULT_LEARNING_RATE", "DEFAULT_MOMENTUM", "ACTIVATIONS"]

PAPER_HIDDEN: tuple[int, ...] = (150, 100, 20)
DEFAULT_LEARNING_RATE = 0.2
DEFAULT_MOMENTUM = 0.6
INITS = ("glorot", "torch")
# Hidden-layer activations: the paper's logistic sigmoid, or tanh (LeCun et al.
# 1998, "Efficient BackProp": zero-centred units keep the gradient alive
# through several layers). The output layer is a sigmoid either way.
ACTIVATIONS = ("sigmoid", "tanh")


@dataclass(frozen=True)
class NetworkConfig:
    """Sizes and learning parameters of the paper's network.

    input_size: length of the flattened observation (75 for ``tuples``).
    hidden: hidden layer sizes (the paper's best: 150, 100, 20).
    output_size: 3 for the ``vector`` action encoding, 2 for ``angle``.
    learning_rate: eta (the paper varied it in 0.2-0.8).
    momentum: alpha (the paper varied it in 0.6-1).
    seed: weight initialisation seed.
    init: ``"glorot"`` (uniform in +-sqrt(6 / (fan_in + fan_out)), biases 0;
        Glorot & Bengio 2010) or ``"torch"`` (PyTorch's nn.Linear default,
        uniform in +-1/sqrt(fan_in) for weights and biases).
    center_inputs: feed ``2 x - 1`` instead of ``x`` (inputs in [0, 1] become
        zero-centred, LeCun et al. 1998, "Efficient BackProp").
    activation: hidden-layer activation, ``"sigmoid"`` (the paper) or
        ``"tanh"``. Imitating the expert from 5,000 one-sample SGD steps, the
        paper's sigmoid network reaches a median aiming error of 75 degrees
        (no better than a constant), the tanh network 10 degrees
        (docs/players.md); the output layer stays a sigmoid.
    """

    input_size: int = 75
    hidden: tuple[int, ...] = PAPER_HIDDEN
    output_size: int = 3
    learning_rate: float = DEFAULT_LEARNING_RATE
    momentum: float = DEFAULT_MOMENTUM
    seed: int = 0
    init: str = "glorot"
    center_inputs: bool = True
    activation: str = "sigmoid"

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if int(self.input_size) < 1 or int(self.output_size) < 1 or any(h < 1 for h in self.hidden):
            raise ValueError(f"layer sizes must be positive integers, got input {self.input_size}, "
                             f"hidden {self.hidden}, output {self.output_size}")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise ValueError(f"learning rate must be a positive number, got {self.learning_rate!r}")
        if not (math.isfinite(self.momentum) and 0.0 <= self.momentum <= 1.0):
            raise ValueError(f"momentum must lie in [0, 1], got {self.momentum!r}")
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"unknown activation {self.activation!r}; known: {', '.join(ACTIVATIONS)}")
        if self.init not in INITS:
            raise ValueError(f"unknown weight initialisation {self.init!r}; known: {', '.join(INITS)}")

    @property
    def sizes(self) -> tuple[int, ...]:
        return (int(self.input_size), *self.hidden, int(self.output_size))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "NetworkConfig":
        known = {f for f in cls.__dataclass_fields__}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown network config keys: {', '.join(sorted(unknown))}")
        d = dict(d)
        if "hidden" in d:
            d["hidden"] = tuple(d["hidden"])
        return cls(**d)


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
