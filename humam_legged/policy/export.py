"""Export of a policy to ONNX with a dynamic batch (the models' deterministic export modules, written to one file).

rsl-rl's ``OnPolicyRunner.export_policy_to_onnx`` passes no dynamic shapes, so its graph is fixed to batch 1.
``export_policy_onnx`` exports the same ``model.as_onnx()`` module (deterministic mean, normalization baked
in) with a symbolic batch, as one self-contained file.
"""

from __future__ import annotations

import inspect
import logging
import os
import warnings

import torch
import torch.nn as nn

EXPORT_BATCH = 3
"""Batch of the tracing input: not 1 (specialised by torch.export) and not 2 (the token count)."""

TORCHVISION_LOGGER = "torch.onnx._internal.exporter._registration"
"""The logger of torch's exporter that warns once per torchvision op when torchvision is not installed."""

SOURCE_TRACE_KEY = "pkg.torch.onnx.stack_trace"
"""Node metadata in which torch's exporter records the Python stack (absolute source paths) of each op."""


def onnx_module(model: nn.Module, verbose: bool = False) -> nn.Module:
    """``model.as_onnx()``: the deterministic export module of an rsl-rl model (ours or rsl-rl's own).

    rsl-rl 5.5.2 dropped the ``verbose`` argument that 5.5.0/5.5.1 and our models take; both are accepted.
    """
    if "verbose" in inspect.signature(model.as_onnx).parameters:
        return model.as_onnx(verbose=verbose)
    return model.as_onnx()


def strip_source_traces(path: str | os.PathLike) -> None:
    """Remove the exporter's per-node source traces and doc strings from the ONNX file at ``path``, in place.

    They hold the absolute paths of the checkout and the Python install that exported the file, so without this
    the same weights exported from two clones give two different files (and a shipped policy names its builder's
    directories). Weights, graph and the file's own ``metadata_props`` are untouched.
    """
    import onnx

    model = onnx.load(os.fspath(path))
    pending = [*model.graph.node, *(node for function in model.functions for node in function.node)]
    nodes = []
    while pending:
        node = pending.pop()
        nodes.append(node)
        for attribute in node.attribute:  # the bodies of If / Loop / Scan, in the graph or in a function
            if attribute.HasField("g"):
                pending.extend(attribute.g.node)
            pending.extend(inner for graph in attribute.graphs for inner in graph.node)
    for node in nodes:
        node.doc_string = ""
        kept = [entry for entry in node.metadata_props if entry.key != SOURCE_TRACE_KEY]
        del node.metadata_props[:]
        node.metadata_props.extend(kept)
    onnx.save(model, os.fspath(path))


def export_policy_onnx(
    model: nn.Module,
    path: str | os.PathLike,
    *,
    dynamo: bool = True,
    opset_version: int = 18,
    verbose: bool = False,
) -> str:
    """Export ``model.as_onnx()`` to ``path`` with input ``obs`` (batch, obs_dim) and output ``actions``; a memory
    actor's export (``RecurrentExport``) adds its state, ``<part>_in`` inputs and ``<part>_out`` outputs of
    (layers, batch, dim), the batch symbolic on the axis its ``batch_axes`` names.

    Args:
        model: An rsl-rl model with ``as_onnx`` (``MambaActor``, ``MLPActor``, ``MLPModel``, ...), or directly
            an export module with ``get_dummy_inputs``/``input_names``/``output_names``.
        path: Output file; parent folders are created.
        dynamo: True (default): ``torch.export``-based exporter with ``dynamic_shapes`` and
            ``external_data=False`` (weights inside the .onnx). False: the deprecated TorchScript exporter
            with ``dynamic_axes``.
        opset_version: ONNX opset (18, as rsl-rl).
        verbose: Passed to the exporter.

    Returns:
        The written path as ``str``. The file holds no source paths (``strip_source_traces``), so it depends only
        on the weights and the exporter, not on where the checkout lies.
    """
    module = onnx_module(model, verbose) if hasattr(model, "as_onnx") else model
    module = module.to("cpu").eval()
    axes = tuple(getattr(module, "batch_axes", ()))  # a recurrent step's state is (layers, batch, dim)
    dummy = tuple(module.get_dummy_inputs())
    axes = axes or tuple(0 for _ in dummy)
    dummy = tuple(
        x.expand(*(EXPORT_BATCH if i == axis else n for i, n in enumerate(x.shape))).contiguous()
        for x, axis in zip(dummy, axes, strict=True)
    )
    input_names = list(module.input_names)
    output_names = list(module.output_names)
    path = os.fspath(path)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    common = dict(input_names=input_names, output_names=output_names, opset_version=opset_version, verbose=verbose)
    with warnings.catch_warnings():
        if dynamo:
            # torch's exporter logs a warning per torchvision op it cannot register (we export none) and
            # torch.export a FutureWarning of its own pytree code: neither is about this policy; both read like errors
            logging.getLogger(TORCHVISION_LOGGER).setLevel(logging.ERROR)
            warnings.filterwarnings("ignore", message=r".*isinstance\(treespec, LeafSpec\)", category=FutureWarning)
            # a memory actor's export: torch's own notes on the batch axis the state shares with the observation,
            # on its size checks, and on nn.LSTM's flattened weights; none is about the exported graph
            warnings.filterwarnings("ignore", message=r".*axis name: batch will not be used", category=UserWarning)
            warnings.filterwarnings("ignore", message=r"_check_is_size will be removed", category=FutureWarning)
            warnings.filterwarnings("ignore", message=r".*_flat_weights.*were assigned", category=UserWarning)
            batch = torch.export.Dim("batch", min=1)
            options = dict(dynamo=True, external_data=False, dynamic_shapes=tuple({axis: batch} for axis in axes))
        else:
            warnings.simplefilter("ignore", DeprecationWarning)  # the legacy exporter warns on every call
            # The closed form is selected by the (constant) token count; the tracer warns about that branch.
            warnings.simplefilter("ignore", torch.jit.TracerWarning)
            names = zip(input_names + output_names, axes + axes, strict=True)
            options = dict(dynamo=False, dynamic_axes={name: {axis: "batch"} for name, axis in names})
        torch.onnx.export(module, dummy, path, **common, **options)
    strip_source_traces(path)
    return path
