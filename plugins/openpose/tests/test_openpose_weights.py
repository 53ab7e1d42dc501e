"""Weights files: round trip, the layouts accepted, and a clear error for each wrong file.

Networks here have 1 or 2 stages (8.4 M / 17.2 M parameters, 34 / 69 MB files) to keep
the suite fast; the layout of further stages is the same.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from reachflow_openpose.network import build_body_network, expected_shapes
from reachflow_openpose.weights import fit_state_dict, load_weights, save_random_weights

from reachflow.components import ComponentError


@pytest.fixture(scope="module")
def one_stage_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return save_random_weights(tmp_path_factory.mktemp("w") / "one.pth", seed=3, stages=1)


@pytest.fixture(scope="module")
def one_stage_state(one_stage_file: Path) -> dict[str, torch.Tensor]:
    return torch.load(one_stage_file, weights_only=True)


def same_tensors(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_random_weights_round_trip_into_a_fresh_network(
    one_stage_file: Path, one_stage_state: dict[str, torch.Tensor]
) -> None:
    net = build_body_network(stages=1)
    assert not same_tensors(net.state_dict(), one_stage_state)  # torch's own init differs
    load_weights(one_stage_file, net)
    assert same_tensors(net.state_dict(), one_stage_state)
    assert {k: tuple(v.shape) for k, v in one_stage_state.items()} == expected_shapes(1)


def test_the_seed_decides_the_weights_and_the_global_random_state_is_untouched(
    tmp_path: Path, one_stage_state: dict[str, torch.Tensor]
) -> None:
    torch.manual_seed(123)
    expected_next = torch.rand(3)
    torch.manual_seed(123)
    save_random_weights(tmp_path / "again.pth", seed=3, stages=1)
    assert torch.equal(torch.rand(3), expected_next)
    again = torch.load(tmp_path / "again.pth", weights_only=True)
    assert same_tensors(again, one_stage_state)
    save_random_weights(tmp_path / "other.pth", seed=4, stages=1)
    other = torch.load(tmp_path / "other.pth", weights_only=True)
    assert not torch.equal(other["model0.conv1_1.weight"], again["model0.conv1_1.weight"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again.pth", "other.pth"]  # no temp


def test_random_weights_keep_activations_at_a_useful_scale(one_stage_file: Path) -> None:
    # He initialisation: after the 12 backbone convolutions the features of noise are still
    # of order 1 (torch's default init shrinks them about 2x per layer, to ~1e-4).
    net = build_body_network(stages=1)
    load_weights(one_stage_file, net)
    image = torch.rand(1, 3, 64, 64, generator=torch.Generator().manual_seed(0)) - 0.5
    with torch.inference_mode():
        features = net.model0(image)
    assert 0.05 < float(features.std()) < 20.0


def test_bare_caffe_names_and_a_module_prefix_are_accepted(
    tmp_path: Path, one_stage_state: dict[str, torch.Tensor]
) -> None:
    bare = {k.split(".", 1)[1]: v for k, v in one_stage_state.items()}
    assert "conv5_5_CPM_L2.weight" in bare
    torch.save(bare, tmp_path / "bare.pth")
    net = build_body_network(stages=1)
    load_weights(tmp_path / "bare.pth", net)
    assert same_tensors(net.state_dict(), one_stage_state)
    wrapped = {"state_dict": {f"module.{k}": v for k, v in one_stage_state.items()}}
    fitted = fit_state_dict(wrapped, stages=1)
    assert same_tensors(fitted, one_stage_state)


def test_a_file_with_more_stages_loads_its_first_ones(tmp_path: Path) -> None:
    path = save_random_weights(tmp_path / "two.pth", seed=5, stages=2)
    two = torch.load(path, weights_only=True)
    net = build_body_network(stages=1)
    load_weights(path, net)
    first_stage = {k: v for k, v in two.items() if not k.startswith("model2_")}
    assert same_tensors(net.state_dict(), first_stage)


def test_a_file_with_fewer_stages_says_which_stages_to_set(one_stage_file: Path) -> None:
    with pytest.raises(ComponentError, match=r"holds 1 stage, .* built with 2; .*'stages: 1'"):
        load_weights(one_stage_file, build_body_network(stages=2))


def test_a_missing_file_says_so_and_where_to_look(tmp_path: Path) -> None:
    with pytest.raises(ComponentError, match=r"nope\.pth does not exist.*'weights' option"):
        load_weights(tmp_path / "nope.pth", build_body_network(stages=1))
    with pytest.raises(ComponentError, match="is a folder"):
        load_weights(tmp_path, build_body_network(stages=1))


def test_a_file_that_is_not_torch_is_named_as_such(tmp_path: Path) -> None:
    (tmp_path / "w.pth").write_bytes(b"<html>404 Not Found</html>\n")
    with pytest.raises(ComponentError, match=r"^w\.pth is not a torch weights file \(it "
                       r"starts with b'<html>40'"):
        load_weights(tmp_path / "w.pth", build_body_network(stages=1))
    (tmp_path / "w.pth").write_bytes(b"")
    with pytest.raises(ComponentError, match=r"not a torch weights file \(it is empty"):
        load_weights(tmp_path / "w.pth", build_body_network(stages=1))


def test_a_truncated_download_is_not_readable(tmp_path: Path, one_stage_file: Path) -> None:
    (tmp_path / "w.pth").write_bytes(one_stage_file.read_bytes()[:100_000])
    with pytest.raises(ComponentError, match=r"^w\.pth is not a readable torch weights file"):
        load_weights(tmp_path / "w.pth", build_body_network(stages=1))


def test_the_legacy_torch_format_of_older_conversions_loads(
    tmp_path: Path, one_stage_state: dict[str, torch.Tensor]
) -> None:
    torch.save(one_stage_state, tmp_path / "old.pth", _use_new_zipfile_serialization=False)
    assert (tmp_path / "old.pth").read_bytes()[:1] == b"\x80"  # a pickle stream, no zip
    net = build_body_network(stages=1)
    load_weights(tmp_path / "old.pth", net)
    assert same_tensors(net.state_dict(), one_stage_state)


@pytest.mark.parametrize(
    ("saved", "found"),
    [
        ([1, 2, 3], "a list"),
        ({"epoch": 3}, "a mapping whose entry 'epoch' is int"),
        ({}, "an empty mapping"),
    ],
)
def test_a_torch_file_that_is_not_a_state_dict(tmp_path: Path, saved: object, found: str) -> None:
    torch.save(saved, tmp_path / "w.pth")
    with pytest.raises(ComponentError, match=rf"not a state dict \(found {found}\).*1 stage"):
        load_weights(tmp_path / "w.pth", build_body_network(stages=1))


def test_missing_unexpected_and_mismatched_keys_are_listed(
    tmp_path: Path, one_stage_state: dict[str, torch.Tensor]
) -> None:
    state = dict(one_stage_state)
    del state["model1_2.conv5_5_CPM_L2.bias"]
    state["model0.conv1_1.weight"] = torch.zeros(64, 4, 3, 3)  # an RGBA-input network
    state["model9.extra.weight"] = torch.zeros(1)
    torch.save(state, tmp_path / "w.pth")
    with pytest.raises(ComponentError) as caught:
        load_weights(tmp_path / "w.pth", build_body_network(stages=1))
    message = str(caught.value)
    assert "\n" not in message
    assert "missing model1_2.conv5_5_CPM_L2.bias" in message
    assert "unexpected model9.extra.weight" in message
    assert "model0.conv1_1.weight is (64, 4, 3, 3) in the file, (64, 3, 3, 3) expected" in message
    assert "1 stage (19 heatmaps, 38 PAF channels)" in message


def test_many_problems_are_cut_to_the_first_few(tmp_path: Path) -> None:
    torch.save({f"layer{i}.weight": torch.zeros(1) for i in range(10)}, tmp_path / "w.pth")
    with pytest.raises(ComponentError, match=r"unexpected layer0\.weight, layer1\.weight, "
                       r"layer2\.weight \(\+7 more\)"):
        load_weights(tmp_path / "w.pth", build_body_network(stages=1))


class RunsCode:
    """Unpickling this would call ``Path.touch(marker)``: what a malicious file does."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[Path]]:
        return (Path.touch, (self.marker,))


@pytest.mark.parametrize("zipped", [True, False], ids=["zip", "legacy"])
def test_a_pickle_of_objects_is_refused_without_running_it(
    tmp_path: Path, one_stage_state: dict[str, torch.Tensor], zipped: bool
) -> None:
    # torch.save writes a pickle; this test writes one on purpose to check that loading
    # refuses it (weights_only=True) and that the code inside never runs.
    marker = tmp_path / "ran"
    state = dict(one_stage_state)
    state["_hook"] = RunsCode(marker)  # type: ignore[assignment]
    torch.save(state, tmp_path / "evil.pth", _use_new_zipfile_serialization=zipped)
    with pytest.raises(ComponentError, match=r"^evil\.pth: refused, it is a pickle of Python "
                       r"objects \(it needs [\w.]+\).*weights_only=True"):
        load_weights(tmp_path / "evil.pth", build_body_network(stages=1))
    assert not marker.exists()


def test_safetensors_without_the_package_is_a_clear_error(tmp_path: Path) -> None:
    try:
        import safetensors  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("safetensors is installed here; the plugin then reads .safetensors")
    (tmp_path / "w.safetensors").write_bytes(b"\0" * 16)
    with pytest.raises(ComponentError, match="safetensors package is not installed"):
        load_weights(tmp_path / "w.safetensors", build_body_network(stages=1))
