"""Loading and writing weights for the body network, without ever running a full pickle.

``torch.load(path, weights_only=True)`` only rebuilds tensors and plain containers: a
file that needs any other Python object is refused, so a weights file from the internet
cannot run code. Every way a file can be wrong (missing, not a torch file, a pickle of
objects, not a state dict, a different network) becomes one :class:`ComponentError`
line that says what was found and what the network expects.

Key names: the layout of :func:`reachflow_openpose.network.expected_shapes`
(``model0.conv1_1.weight`` …, as pytorch-openpose names them). Also accepted, because
conversions of the CMU caffemodel produce them: the bare caffe layer names
(``conv1_1.weight``, ``Mconv7_stage6_L2.bias``; they are unique across the network), a
``module.`` prefix on every key (a model saved from ``DataParallel``), and a checkpoint
dict holding the state dict under ``state_dict``. A file with more stages than the
network is loaded into uses the first ones (each CMU stage is trained to predict on its
own); fewer stages is an error that says which ``stages`` to set.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from reachflow.api import ComponentError, atomic_write
from reachflow_openpose.network import (
    DEFAULT_STAGES,
    HEATMAP_CHANNELS,
    MAX_STAGES,
    PAF_CHANNELS,
    block_layout,
    build_body_network,
    expected_shapes,
)

if TYPE_CHECKING:
    from torch import nn

SHOWN = 3
"""How many missing / unexpected / mismatched keys an error lists before "+N more"."""

_STAGE_OF_BLOCK = re.compile(r"^model(\d+)_[12]\.")
_STAGE_OF_LAYER = re.compile(r"(?:_stage(\d+)_|^conv5_\d_CPM_)")


def describe_network(stages: int) -> str:
    return (
        f"the OpenPose COCO-18 body network with {stages} stage{'s' if stages > 1 else ''} "
        f"({HEATMAP_CHANNELS} heatmaps, {PAF_CHANNELS} PAF channels)"
    )


def load_weights(path: str | Path, net: nn.Module) -> None:
    """Load a weights file into ``net`` (built by :func:`build_body_network`).

    ``path`` is a ``torch.save``d state dict (``.pth``/``.pt``), or a ``.safetensors``
    file when the ``safetensors`` package happens to be installed (it is not a dependency).
    Raises :class:`ComponentError` when the file is missing, unreadable, a pickle of
    objects, not a state dict, or does not fit the network.
    """
    path = Path(path)
    if not path.is_file():
        what = "is a folder, not a file" if path.is_dir() else "does not exist"
        raise ComponentError(
            f"openpose weights file {path} {what}; give the path of the converted CMU body "
            "model (see the reachflow-openpose README) in the pose_model's 'weights' option"
        )
    raw = _read_safetensors(path) if path.suffix == ".safetensors" else _read_torch(path)
    stages = int(getattr(net, "stages", DEFAULT_STAGES))
    state = fit_state_dict(raw, stages, name=path.name)
    import torch

    with torch.no_grad():
        net.load_state_dict({k: v.to(torch.float32) for k, v in state.items()}, strict=True)


TORCH_MAGIC = (b"PK\x03\x04", b"\x80")
"""How a torch.save file starts: a zip archive (torch >= 1.6), or a pickle stream (the
legacy format, which older conversions of the CMU model use and weights_only reads)."""


def _read_torch(path: Path) -> Any:
    import pickle

    import torch

    with path.open("rb") as stream:
        head = stream.read(16)
    if not head.startswith(TORCH_MAGIC):
        found = "it is empty" if not head else f"it starts with {head[:8]!r}"
        raise ComponentError(
            f"{path.name} is not a torch weights file ({found}; torch.save writes a zip "
            "archive); give a file written by torch.save(model.state_dict(), path)"
        )
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as error:
        raise ComponentError(
            f"{path.name}: refused, it is a pickle of Python objects ({_refusal(error)}) and "
            "reachflow loads weights only with torch.load(weights_only=True); re-save just "
            "the tensors: torch.save(model.state_dict(), 'weights.pth')"
        ) from None
    except Exception as error:  # a truncated or corrupt archive
        detail = str(error).splitlines()[0][:160] if str(error) else "unreadable"
        raise ComponentError(
            f"{path.name} is not a readable torch weights file ({type(error).__name__}: "
            f"{detail}); download or convert it again"
        ) from None


def _refusal(error: Exception) -> str:
    """What torch's long weights-only refusal objects to, in a few words."""
    text = str(error)
    match = re.search(r"Unsupported global: GLOBAL (\S+)", text)
    if match:
        return f"it needs {match.group(1)}"
    match = re.search(r"WeightsUnpickler error:\s*([^\n]{1,120})", text)
    return match.group(1).strip() if match else type(error).__name__


def _read_safetensors(path: Path) -> Any:
    try:
        from safetensors.torch import load_file
    except ImportError:
        raise ComponentError(
            f"{path.name} is a .safetensors file, but the safetensors package is not "
            "installed; install it (pip install safetensors) or convert the file with "
            "torch.save(state_dict, 'weights.pth')"
        ) from None
    try:
        return load_file(str(path), device="cpu")
    except Exception as error:
        raise ComponentError(
            f"{path.name} is not a readable safetensors file ({type(error).__name__}: "
            f"{str(error)[:160]})"
        ) from None


def fit_state_dict(raw: Any, stages: int, *, name: str = "weights") -> dict[str, Any]:
    """``raw`` as loaded from a file → exactly the keys of a ``stages``-stage network.

    Normalises the accepted key layouts (module docstring), drops later stages the
    network does not have, and raises :class:`ComponentError` naming the first few
    missing, unexpected and mismatched keys otherwise.
    """
    import torch

    if isinstance(raw, Mapping) and "state_dict" in raw and isinstance(raw["state_dict"], Mapping):
        raw = raw["state_dict"]
    if not (
        isinstance(raw, Mapping)
        and raw
        and all(isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in raw.items())
    ):
        raise ComponentError(
            f"{name} is not a state dict (found {_describe_object(raw)}); expected a mapping "
            f"of parameter names to tensors for {describe_network(stages)}, as written by "
            "torch.save(model.state_dict(), path)"
        )
    state = _canonical_names(dict(raw))
    expected = expected_shapes(stages)
    file_stages = _stages_in(state)
    if 0 < file_stages < stages:
        raise ComponentError(
            f"{name} holds {file_stages} stage{'s' if file_stages > 1 else ''}, the network "
            f"was built with {stages}; set the pose_model option 'stages: {file_stages}' "
            "(or fewer) for these weights"
        )
    state = {k: v for k, v in state.items() if not _later_stage(k, stages)}
    missing = [k for k in expected if k not in state]
    unexpected = [k for k in state if k not in expected]
    mismatched = [
        f"{k} is {tuple(state[k].shape)} in the file, {expected[k]} expected"
        for k in expected
        if k in state and tuple(state[k].shape) != expected[k]
    ]
    if missing or unexpected or mismatched:
        problems = []
        if missing:
            problems.append(f"missing {_first(missing)}")
        if unexpected:
            problems.append(f"unexpected {_first(unexpected)}")
        if mismatched:
            problems.append(f"shape {_first(mismatched)}")
        raise ComponentError(
            f"{name} does not fit {describe_network(stages)}: {'; '.join(problems)}; "
            "expected key names like model0.conv1_1.weight (pytorch-openpose's layout of "
            "CMU's pose_iter_440000), see reachflow_openpose.network.expected_shapes()"
        )
    return state


def _canonical_names(state: dict[str, Any]) -> dict[str, Any]:
    """Strip a common ``module.`` prefix; give bare caffe layer names their block."""
    if all(k.startswith("module.") for k in state):
        state = {k.removeprefix("module."): v for k, v in state.items()}
    block_of_layer = {
        spec.name: block for block, specs in block_layout(MAX_STAGES).items() for spec in specs
    }
    renamed: dict[str, Any] = {}
    for key, value in state.items():
        layer = key.rsplit(".", 1)[0]
        block = block_of_layer.get(layer)
        renamed[f"{block}.{key}" if block is not None else key] = value
    return renamed


def _stage_of(key: str) -> int | None:
    match = _STAGE_OF_BLOCK.match(key)
    if match:
        return int(match.group(1))
    match = _STAGE_OF_LAYER.search(key)
    if match:
        return int(match.group(1)) if match.group(1) else 1
    return None


def _stages_in(state: Mapping[str, Any]) -> int:
    return max((s for k in state if (s := _stage_of(k)) is not None), default=0)


def _later_stage(key: str, stages: int) -> bool:
    stage = _stage_of(key)
    return stage is not None and stage > stages


def _first(items: list[str]) -> str:
    shown = ", ".join(items[:SHOWN])
    return shown + (f" (+{len(items) - SHOWN} more)" if len(items) > SHOWN else "")


def _describe_object(obj: Any) -> str:
    if isinstance(obj, Mapping):
        if not obj:
            return "an empty mapping"
        key, value = next(iter(obj.items()))
        return f"a mapping whose entry {key!r} is {type(value).__name__}"
    return f"a {type(obj).__name__}"


def save_random_weights(
    path: str | Path, seed: int = 0, stages: int = DEFAULT_STAGES
) -> Path:
    """Write a randomly initialised ``stages``-stage network's state dict to ``path``.

    For tests and benchmarks: the same ``seed`` gives the same tensors, and the global
    torch random state is left as it was. The file is written atomically (a temporary
    file in the same folder, fsynced, then renamed), so a reader never sees half of it.
    About 4 MB per million parameters: 6 stages 52.3 M (209 MB), 2 stages 17.2 M.
    """
    import torch

    path = Path(path)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        net = build_body_network(stages)
        _scale_for_random_use(net)
    with atomic_write(path) as stream:
        torch.save(net.state_dict(), stream)
    return path


def _scale_for_random_use(net: nn.Module) -> None:
    """He-normal weights, zero biases: activations neither vanish nor explode through
    the depth of the network, so a random model's timing is that of a real one (no
    denormal floats) and its outputs are well-scaled noise rather than zeros."""
    import torch
    from torch import nn

    with torch.no_grad():
        for module in net.modules():
            if isinstance(module, nn.Conv2d):
                nn.init.kaiming_normal_(module.weight, nonlinearity="relu")
                nn.init.zeros_(module.bias)
