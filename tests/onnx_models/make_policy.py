"""Builds the tiny ONNX policy the runtime's policy tests run through tract, its manifest,
and reference actions computed with onnxruntime (an independent implementation).

Usage: make_policy.py OUT_DIR

Writes to OUT_DIR:
- policy.onnx: the GAIT policy interface (docs/architecture.md § Policies) with a symbolic
  batch dimension "B": inputs image [B,3,84,84] (0..255), pose [B,5], t [B,1], exclusions
  [B,4,7], recent_actions [B,3,5]; output action [B,5] in [-1, 1]. Inside: image / 255,
  a strided conv, relu and a global average pool, concatenated with the flattened vector
  inputs, then a two-layer tanh MLP.
- policy.json: its manifest (scene fingerprint "any").
- policy_batch1.onnx: the same weights with a fixed batch of 1 (as exported by a tracer
  without dynamic axes).
- renamed_input.onnx: the same graph with input "t" called "time" (a model that does not
  match the manifest).
- sqrt_pose.onnx: action = sqrt(pose), NaN for a negative pose component (to test that a
  non-finite output is an error).
- reference.json: the observations (vector parts; images by formula) and the actions
  onnxruntime computes for them.

Deterministic: weights come from a seeded numpy generator. Observation k is built by
formulas the Rust test reproduces exactly (all in float32 arithmetic).
"""

import json
import math
import os
import sys

import numpy as np
import onnx
import onnxruntime as ort
from onnx import TensorProto, helper, numpy_helper

SIZE = 84
SLOTS = 4
HISTORY = 3
OBSERVATIONS = 5
F = np.float32


def image(k):
    """Observation k's image, HxWx3 uint8 (rows top to bottom): the Rust test's formula."""
    y, x, c = np.meshgrid(np.arange(SIZE), np.arange(SIZE), np.arange(3), indexing="ij")
    return ((x * 13 + y * 7 + c * 50 + k * 31 + (x * y * (k + 1)) % 17) % 256).astype(np.uint8)


def vectors(k):
    """Observation k's vector inputs, float32, with the Rust test's formulas."""
    pose = np.array([F((k * 7 + i * 3) % 11) / F(5) - F(1) for i in range(5)], F)
    t = np.array([F(k) / F(15)], F)
    exclusions = np.zeros((SLOTS, 7), F)
    for j in range(k % (SLOTS + 1)):
        for f in range(6):
            exclusions[j, f] = F((k + 2 * j + 3 * f) % 9) / F(4) - F(1)
        exclusions[j, 6] = F((k + j) % 5) / F(4) + F(0.3)
    recent = np.array([[F((k * 5 + h * 11 + a * 2) % 13) / F(6) - F(1) for a in range(5)] for h in range(HISTORY)], F)
    return pose, t, exclusions, recent


def weights(rng):
    return {
        "conv_w": rng.normal(0, 0.4, (8, 3, 6, 6)).astype(F),
        "conv_b": rng.normal(0, 0.1, (8,)).astype(F),
        "fc1_w": rng.normal(0, 1.5 / math.sqrt(57), (16, 57)).astype(F),
        "fc1_b": rng.normal(0, 0.1, (16,)).astype(F),
        "fc2_w": rng.normal(0, 1.5 / math.sqrt(16), (5, 16)).astype(F),
        "fc2_b": rng.normal(0, 0.1, (5,)).astype(F),
        "inv255": np.array(1.0 / 255.0, F),
    }


def build(w, batch, t_name="t"):
    nodes = [
        helper.make_node("Mul", ["image", "inv255"], ["scaled"]),
        helper.make_node("Conv", ["scaled", "conv_w", "conv_b"], ["c"], strides=[6, 6]),
        helper.make_node("Relu", ["c"], ["r"]),
        helper.make_node("GlobalAveragePool", ["r"], ["g"]),
        helper.make_node("Flatten", ["g"], ["features"], axis=1),
        helper.make_node("Flatten", ["exclusions"], ["excl_flat"], axis=1),
        helper.make_node("Flatten", ["recent_actions"], ["recent_flat"], axis=1),
        helper.make_node("Concat", ["features", "pose", t_name, "excl_flat", "recent_flat"], ["x"], axis=1),
        helper.make_node("Gemm", ["x", "fc1_w", "fc1_b"], ["h"], transB=1),
        helper.make_node("Tanh", ["h"], ["ht"]),
        helper.make_node("Gemm", ["ht", "fc2_w", "fc2_b"], ["logits"], transB=1),
        helper.make_node("Tanh", ["logits"], ["action"]),
    ]
    inits = [numpy_helper.from_array(a, n) for n, a in w.items()]
    inputs = [
        helper.make_tensor_value_info("image", TensorProto.FLOAT, [batch, 3, SIZE, SIZE]),
        helper.make_tensor_value_info("pose", TensorProto.FLOAT, [batch, 5]),
        helper.make_tensor_value_info(t_name, TensorProto.FLOAT, [batch, 1]),
        helper.make_tensor_value_info("exclusions", TensorProto.FLOAT, [batch, SLOTS, 7]),
        helper.make_tensor_value_info("recent_actions", TensorProto.FLOAT, [batch, HISTORY, 5]),
    ]
    graph = helper.make_graph(nodes, "gait_test_policy", inputs, [helper.make_tensor_value_info("action", TensorProto.FLOAT, [batch, 5])], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)], producer_name="gait-tests")
    model.ir_version = 8
    onnx.checker.check_model(model)
    return model


def build_sqrt_pose():
    """The policy interface around action = sqrt(pose)."""
    inputs = [
        helper.make_tensor_value_info("image", TensorProto.FLOAT, ["B", 3, SIZE, SIZE]),
        helper.make_tensor_value_info("pose", TensorProto.FLOAT, ["B", 5]),
        helper.make_tensor_value_info("t", TensorProto.FLOAT, ["B", 1]),
        helper.make_tensor_value_info("exclusions", TensorProto.FLOAT, ["B", SLOTS, 7]),
        helper.make_tensor_value_info("recent_actions", TensorProto.FLOAT, ["B", HISTORY, 5]),
    ]
    nodes = [helper.make_node("Sqrt", ["pose"], ["action"])]
    graph = helper.make_graph(nodes, "gait_sqrt_pose", inputs, [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["B", 5])])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)], producer_name="gait-tests")
    model.ir_version = 8
    onnx.checker.check_model(model)
    return model


def manifest():
    return {
        "format_version": 1,
        "algorithm": "drqv2",
        "observation": {
            "image": {"width": SIZE, "height": SIZE, "channel_order": "rgb", "pixel_scale": 1.0, "channels": ["rgb"]},
            "vectors": [
                {"name": "pose", "shape": [5]},
                {"name": "t", "shape": [1]},
                {"name": "exclusions", "shape": [SLOTS, 7]},
                {"name": "recent_actions", "shape": [HISTORY, 5]},
            ],
        },
        "action_step_sizes": [0.25] * 5,
        "steps": 15,
        "exclusion_slots": SLOTS,
        "renderer": {"observation_size": SIZE, "vertical_fov": math.pi / 3.0, "shading_version": 1},
        "scene_fingerprint": "any",
        "reward_version": 3,
        "training": {"steps": 0, "evaluation_return": 0.0, "date": "2026-12-12"},
    }


def main(out):
    os.makedirs(out, exist_ok=True)
    w = weights(np.random.default_rng(11))
    path = os.path.join(out, "policy.onnx")
    onnx.save(build(w, "B"), path)
    onnx.save(build(w, 1), os.path.join(out, "policy_batch1.onnx"))
    onnx.save(build(w, "B", t_name="time"), os.path.join(out, "renamed_input.onnx"))
    onnx.save(build_sqrt_pose(), os.path.join(out, "sqrt_pose.onnx"))
    with open(os.path.join(out, "policy.json"), "w") as f:
        json.dump(manifest(), f, indent=2)
        f.write("\n")

    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    obs = [(image(k), *vectors(k)) for k in range(OBSERVATIONS)]
    feed = {
        "image": np.stack([img.astype(F).transpose(2, 0, 1) for img, *_ in obs]),
        "pose": np.stack([o[1] for o in obs]),
        "t": np.stack([o[2] for o in obs]),
        "exclusions": np.stack([o[3] for o in obs]),
        "recent_actions": np.stack([o[4] for o in obs]),
    }
    actions = sess.run(None, feed)[0]
    # One at a time too: the reference must not depend on the batch.
    singles = np.concatenate([sess.run(None, {k: v[i : i + 1] for k, v in feed.items()})[0] for i in range(OBSERVATIONS)])
    assert np.allclose(actions, singles, atol=1e-6), (actions, singles)
    reference = {
        "size": SIZE,
        "observations": [
            {"pose": o[1].tolist(), "t": float(o[2][0]), "exclusions": o[3].tolist(), "recent_actions": o[4].tolist()} for o in obs
        ],
        "actions": actions.astype(np.float64).tolist(),
    }
    with open(os.path.join(out, "reference.json"), "w") as f:
        json.dump(reference, f, indent=2)
        f.write("\n")
    print(actions)


if __name__ == "__main__":
    main(sys.argv[1])
