"""Style imitation (docs/architecture.md § Style imitation): reference folders, the
Seq2Seq ConvLSTM's training on synthetic references whose flow follows a per-style
rule, export and parity through the runtime (`gait.StyleModel`), per-style models,
fine-tuning within its budget, resuming, and the errors of bad folders."""

import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import torch

import gait
from gait_trainer.cli import main
from gait_trainer.style import ModelConfig, ParityError, ReferenceFolderError, StyleNet, StyleTrainConfig, load_model, load_references, train_style
from gait_trainer.style.data import CHANNEL_NAMES, CHANNELS, FLOW, FLOW_LIMIT_PX, HEIGHT, KEYPOINTS, STYLES, WIDTH, Windows
from gait_trainer.style.export import MODEL_JSON, MODEL_ONNX, MODEL_PT, export_model, parity
from gait_trainer.style.model import aee, constant_velocity, parameters

#: The test network: small enough for seconds of training on 2 cores.
TINY = dict(channels=(8, 8), hidden=8, threads=1, checkpoint_seconds=1e9)
#: Hand-held shake of the synthetic camera: a Gaussian jitter of the flow, independent
#: between steps, of this σ per component, feature pixels.
SHAKE_PX = 0.6


def synthetic_reference(style: str, seed: int, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features [T, 18, 20, 40], camera [T, 5] and steps [T, 5] of a shot whose flow is
    the style's steady move plus a hand-held shake: "side" trucks
    (uniform dx), "rise" cranes up (uniform dy). The constant-
    velocity baseline repeats the last step's shake (an endpoint error of about
    1.77 σ); a model that learns the style's move from the past steps errs by the shake
    alone (1.25 σ)."""
    rng = np.random.default_rng(seed)
    speed = 1.5
    ys, xs = np.mgrid[0:HEIGHT, 0:WIDTH].astype(np.float32)
    cx, cy = (WIDTH - 1) / 2, (HEIGHT - 1) / 2
    features = np.zeros((steps, CHANNELS, HEIGHT, WIDTH), np.float32)
    step = np.zeros((steps, 5), np.float32)
    camera = np.zeros((steps, 5), np.float32)
    color = rng.uniform(0.2, 0.8, 3).astype(np.float32)
    offsets = rng.normal(0, 3, (13, 2))
    for t in range(steps):
        shake = rng.normal(0, SHAKE_PX, 2).astype(np.float32)
        features[t, 13:16] = color[:, None, None] * (0.6 + 0.4 * xs / WIDTH)
        for k in range(13):
            px, py = cx + offsets[k, 0] + 2 * np.sin(0.3 * t), cy + offsets[k, 1]
            features[t, k] = np.exp(-((xs - px) ** 2 + (ys - py) ** 2) / 2.0)
        if t == 0:
            continue
        if style == "side":
            features[t, 16] = speed + shake[0]
            features[t, 17] = shake[1]
            step[t] = [0.05 * speed, 0, 0, 0.01 * shake[0], 0.01 * shake[1]]
        else:
            features[t, 16] = shake[0]
            features[t, 17] = speed + shake[1]
            step[t] = [0, 0.05 * speed, 0, 0.01 * shake[0], 0.01 * shake[1]]
        camera[t] = camera[t - 1] + step[t]
    return features, camera, step


def write_folder(folder: Path, refs: list[tuple[str, str, int, int]], styles: list[str] | None = None) -> Path:
    """A reference folder in the runtime's format: refs are (style, split, seed, steps)."""
    folder.mkdir(parents=True, exist_ok=True)
    entries = []
    for i, (style, split, seed, steps) in enumerate(refs):
        name = f"r{i:04d}"
        features, camera, step = synthetic_reference(style, seed, steps)
        np.save(folder / f"{name}.features.npy", features)
        np.save(folder / f"{name}.camera.npy", camera)
        np.save(folder / f"{name}.step.npy", step)
        entries.append({"name": name, "style": style, "scene": f"builtin:room?seed={seed}", "split": split, "seed": seed, "steps": steps})
    doc = {
        "format": "gait-references", "format_version": 1, "step_hz": 8.0,
        "feature": {"width": WIDTH, "height": HEIGHT, "channels": CHANNELS, "names": list(CHANNEL_NAMES)},
        "styles": styles or sorted({r[0] for r in refs}, key=STYLES.index),
        "references": entries,
    }
    (folder / "references.json").write_text(json.dumps(doc, indent=2))
    return folder


REFS = [(s, split, 10 * k + i, 36) for i, s in enumerate(("side", "rise")) for k, split in enumerate(["train"] * 4 + ["holdout"] * 2)]


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    """One torch thread: on 2 busy cores, OpenMP's second thread only waits."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def refs(tmp_path_factory) -> Path:
    return write_folder(tmp_path_factory.mktemp("style") / "refs", REFS)


@pytest.fixture(scope="module")
def trained(refs, tmp_path_factory):
    """The style-conditioned model (S = 2) after 250 steps, exported into its run folder
    with the parity check on the folder's windows."""
    run = tmp_path_factory.mktemp("style") / "run"
    # lr 3e-3 (the paper's is 1e-3): at 1e-3 the tiny network still predicts both
    # styles' mean move after 250 steps.
    config = StyleTrainConfig(references=str(refs), epochs=1000, max_steps=250, batch_size=8, lr=3e-3, **TINY)
    return run, train_style(config, run, progress=False)


def rows(run: Path) -> list[dict]:
    import csv

    with (run / "train.csv").open() as f:
        return [{k: float(v) for k, v in r.items() if v != ""} for r in csv.DictReader(f)]


def test_windows_pair_m_past_steps_with_the_next_n(refs):
    folder = load_references(refs)
    assert [r.style for r in folder.references].count("side") == 6 and folder.styles == ["side", "rise"]
    train = folder.split("train")
    w = Windows(train, {"side": 0, "rise": 1})
    assert len(w) == len(train) * (36 - 16 + 1)
    b = w.batch([0, len(w) - 1])
    assert b["past"].shape == (2, 8, 18, 20, 40) and b["flow"].shape == (2, 8, 2, 20, 40)
    assert b["keypoints"].shape == (2, 8, 13, 20, 40) and b["step"].shape == (2, 8, 5)
    last = train[-1]
    np.testing.assert_array_equal(b["past"][1], last.features[20:28])
    np.testing.assert_array_equal(b["flow"][1], last.features[28:36, FLOW])
    np.testing.assert_array_equal(b["keypoints"][1], last.features[28:36, KEYPOINTS])
    np.testing.assert_array_equal(b["step"][1], last.step[28:36])
    np.testing.assert_array_equal(b["style"], [[1, 0], [0, 1]])


def test_endpoint_error_and_the_constant_velocity_baseline():
    past = torch.zeros(1, 8, 18, 20, 40)
    past[:, -1, 16], past[:, -1, 17] = 3.0, 4.0
    cv = constant_velocity(past, 8)
    assert cv.shape == (1, 8, 2, 20, 40)
    assert float(aee(cv, torch.zeros_like(cv))) == pytest.approx(5.0)


def test_the_first_convlstm_step_is_the_step_from_zero_states():
    torch.manual_seed(0)
    net = StyleNet(ModelConfig(styles=["side"], channels=(4, 6), hidden=5))
    x = torch.rand(3, 6, 5, 10)
    zero = torch.zeros(3, 5, 5, 10)
    for a, b in zip(net.cell.first(x), net.cell(x, zero, zero)):
        torch.testing.assert_close(a, b, rtol=0, atol=1e-6)


def test_training_beats_its_start_and_the_constant_velocity_baseline(trained):
    run, summary = trained
    log = rows(run)
    start, best = log[0], summary["best"]
    assert start["step"] == 0 and summary["steps"] == 250
    assert best["holdout_loss"] < 0.5 * start["holdout_loss"], (start, best)
    # The references' shake makes repeating the last flow err by about 1.77 σ; the
    # style's steady move plus the shake, 1.25 σ.
    assert best["holdout_aee"] < 0.85 * best["constant_velocity_aee"], best
    assert start["holdout_aee"] > best["constant_velocity_aee"]
    assert summary["samples_per_s"] > 0 and summary["train_windows"] == 8 * 21 and summary["holdout_windows"] == 4 * 21


def test_export_runs_in_the_runtime_as_in_pytorch(trained, refs):
    run, summary = trained
    p = summary["export"]["parity"]
    assert p["inputs"] == "references" and p["samples"] == 16
    assert set(p["max_abs_diff"]) == {"flow", "keypoints", "step"}
    assert max(p["max_abs_diff"].values()) <= 1e-4, p
    manifest = json.loads((run / MODEL_JSON).read_text())
    assert manifest["format"] == "gait-style-model" and manifest["format_version"] == 1
    assert (manifest["past_steps"], manifest["future_steps"], manifest["step_hz"]) == (8, 8, 8.0)
    assert manifest["feature"] == {"width": 40, "height": 20, "channels": 18}
    assert manifest["styles"] == ["side", "rise"]
    t = manifest["training"]
    assert t["steps"] == summary["best"]["step"] and t["references"] == 8 and t["holdout_aee"] == pytest.approx(summary["best"]["holdout_aee"])
    assert t["constant_velocity_aee"] > t["holdout_aee"] and isinstance(t["date"], str)

    import onnx

    graph = onnx.load(str(run / MODEL_ONNX)).graph
    dims = lambda v: [d.dim_param or d.dim_value for d in v.type.tensor_type.shape.dim]
    assert [(i.name, dims(i)) for i in graph.input] == [("past", ["B", 8, 18, 20, 40]), ("style", ["B", 2])]
    assert [(o.name, dims(o)) for o in graph.output] == [("flow", ["B", 8, 2, 20, 40]), ("keypoints", ["B", 8, 13, 20, 40]), ("step", ["B", 8, 5])]

    model = gait.StyleModel.load(str(run))
    assert model.styles == ["side", "rise"] and model.past_steps == 8 and model.future_steps == 8
    # Any batch (the dimension is symbolic); the same inputs, bit-identical outputs.
    w = Windows(load_references(refs).split("holdout"), {"side": 0, "rise": 1}).batch([0, 30, 70])
    flow, keypoints, step = model.predict(w["past"], np.array([0, 0, 1]))
    assert flow.shape == (3, 8, 2, 20, 40) and keypoints.shape == (3, 8, 13, 20, 40) and step.shape == (3, 8, 5)
    again = model.predict(w["past"], [0, 0, 1])
    assert all(np.array_equal(a, b) for a, b in zip((flow, keypoints, step), again))
    net, _ = load_model(run)
    with torch.no_grad():
        expected = net(torch.from_numpy(w["past"]), torch.from_numpy(w["style"]))
    assert max(float(np.abs(e.numpy() - g).max()) for e, g in zip(expected, (flow, keypoints, step))) <= 1e-4
    # A flow past the limit (a point that left the view) counts as the limit, in the
    # runtime as in training.
    wild = w["past"].copy()
    wild[0, 5, 16, 3, 4], wild[1, 7, 17, 10, 10] = 1500.0, -900.0
    clipped = wild.copy()
    clipped[:, :, 16:18] = np.clip(clipped[:, :, 16:18], -FLOW_LIMIT_PX, FLOW_LIMIT_PX)
    assert all(np.array_equal(a, b) for a, b in zip(model.predict(wild, [0, 0, 1]), model.predict(clipped, [0, 0, 1])))
    assert not np.array_equal(model.predict(wild, [0, 0, 1])[0], flow)
    # The learned move: the "rise" item's predicted flow points down the image, the
    # "side" items' right.
    assert flow[2, :, 1].mean() > 1.0 and abs(flow[2, :, 0].mean()) < 0.5
    assert flow[0, :, 0].mean() > 1.0 and abs(flow[0, :, 1].mean()) < 0.5


def test_parity_fails_when_the_networks_differ(trained, tmp_path):
    run, _ = trained
    net, record = load_model(run)
    export_model(net, tmp_path / "m", record, check=False)
    with torch.no_grad():
        net.decoder[-1].bias[0] += 0.01
    with pytest.raises(ParityError, match=r"parity check failed: .*style_model.onnx.* in flow"):
        parity(net, tmp_path / "m")


def test_runtime_refuses_bad_input_with_python_errors(trained, tmp_path):
    run, _ = trained
    model = gait.StyleModel.load(str(run))
    past = np.zeros((2, 8, 18, 20, 40), np.float32)
    with pytest.raises(ValueError, match=r"past: expected shape \(B, 8, 18, 20, 40\)"):
        model.predict(np.zeros((2, 7, 18, 20, 40), np.float32), [0, 1])
    with pytest.raises(ValueError, match="style column 2 is out of range: the model has 2 styles"):
        model.predict(past, [0, 2])
    with pytest.raises(ValueError, match=r"style: expected shape \(2,\)"):
        model.predict(past, [0])
    with pytest.raises(ValueError, match="integer style columns"):
        model.predict(past, [0.0, 1.0])
    with pytest.raises(ValueError, match="negative style column"):
        model.predict(past, [0, -1])
    bad = past.copy()
    bad[1, 3, 16, 2, 2] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        model.predict(bad, [0, 1])
    with pytest.raises(OSError, match=r"style_model\.json"):
        gait.StyleModel.load(str(tmp_path / "nowhere"))


def test_a_per_style_model_has_one_style_column(refs, tmp_path):
    summary = train_style(StyleTrainConfig(references=str(refs), styles=["rise"], epochs=1, max_steps=10, batch_size=8, **TINY), tmp_path / "rise", progress=False)
    assert summary["styles"] == ["rise"] and summary["train_windows"] == 4 * 21 and summary["holdout_windows"] == 2 * 21
    model = gait.StyleModel.load(str(tmp_path / "rise"))
    assert model.styles == ["rise"]
    net, _ = load_model(tmp_path / "rise")
    assert net.encoder[0].in_channels == 18 + 1
    flow, _, _ = model.predict(np.zeros((1, 8, 18, 20, 40), np.float32), [0])
    assert flow.shape == (1, 8, 2, 20, 40)
    with pytest.raises(ValueError, match="out of range: the model has 1 styles"):
        model.predict(np.zeros((1, 8, 18, 20, 40), np.float32), [1])


def test_finetune_stays_in_its_budget_and_writes_a_loadable_model(trained, tmp_path, capsys):
    run, base = trained
    user = write_folder(tmp_path / "user", [("rise", "train", 500 + i, 30) for i in range(3)] + [("rise", "holdout", 600, 30)], styles=["rise"])
    out = tmp_path / "ft"
    started = time.perf_counter()
    rc = main(["style", "finetune", "--from", str(run), "--references", str(user), "--minutes", "0.05", "--out", str(out), "--threads", "1", "--no-progress"])
    wall = time.perf_counter() - started
    assert rc == 0, capsys.readouterr().err
    summary = json.loads(capsys.readouterr().out)
    assert summary["elapsed_s"] <= 3.0 + 1.5, summary  # the budget plus at most a batch and a validation
    assert summary["steps"] > 0 and wall < 30
    manifest = json.loads((out / MODEL_JSON).read_text())
    assert manifest["styles"] == ["side", "rise"] and manifest["training"]["fine_tuned"] is True
    assert manifest["training"]["steps"] >= base["best"]["step"]
    assert max(summary["export"]["parity"]["max_abs_diff"].values()) <= 1e-4
    assert gait.StyleModel.load(str(out)).styles == ["side", "rise"]
    # It started from the exported weights: its first row is the base model's loss there.
    from gait_trainer.style.train import evaluate

    net, _ = load_model(run)
    folder = load_references(user)
    start = evaluate(net, Windows(folder.split("holdout"), {"side": 0, "rise": 1}))
    assert rows(out)[0]["holdout_loss"] == pytest.approx(start["loss"], rel=1e-5)


def test_finetune_refuses_a_style_the_model_does_not_know(trained, tmp_path, capsys):
    run, _ = trained
    user = write_folder(tmp_path / "user", [("side", "train", 1, 20), ("orbit", "train", 2, 20)])
    rc = main(["style", "finetune", "--from", str(run), "--references", str(user), "--minutes", "0.05", "--out", str(tmp_path / "ft"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "references.json: reference r0001 has style 'orbit'" in err and "side, rise" in err, err


def test_a_resumed_run_ends_where_an_uninterrupted_one_does(refs, tmp_path):
    def config(steps):
        return StyleTrainConfig(references=str(refs), epochs=1000, max_steps=steps, batch_size=8, **TINY)

    train_style(config(30), tmp_path / "straight", progress=False, export=False)
    train_style(config(12), tmp_path / "cut", progress=False, export=False)
    assert torch.load(tmp_path / "cut" / "checkpoint.pt", weights_only=False)["state"]["step"] == 12
    summary = train_style(None, tmp_path / "cut", resume=True, budgets={"max_steps": 30}, progress=False, export=False)
    assert summary["steps"] == 30 and summary["epochs"] == 1
    a = torch.load(tmp_path / "straight" / "checkpoint.pt", weights_only=False)["model"]
    b = torch.load(tmp_path / "cut" / "checkpoint.pt", weights_only=False)["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    with pytest.raises(FileExistsError, match="already holds a run"):
        train_style(config(30), tmp_path / "cut", progress=False, export=False)


def test_sigterm_stops_the_run_after_a_step_with_a_checkpoint(refs, tmp_path):
    run = tmp_path / "run"
    late = []
    previous = signal.signal(signal.SIGTERM, lambda *_: late.append(True))  # a signal after the run must not end pytest
    timer = threading.Timer(1.5, os.kill, (os.getpid(), signal.SIGTERM))
    try:
        timer.start()
        with pytest.raises(SystemExit) as stopped:
            train_style(StyleTrainConfig(references=str(refs), epochs=1000, max_steps=400, batch_size=8, **TINY), run, progress=False, export=False)
    finally:
        timer.cancel()
        signal.signal(signal.SIGTERM, previous)
    assert stopped.value.code == 128 + signal.SIGTERM and not late
    step = torch.load(run / "checkpoint.pt", weights_only=False)["state"]["step"]
    assert 0 < step < 400
    assert train_style(None, run, resume=True, budgets={"max_steps": step + 3}, progress=False, export=False)["steps"] == step + 3


def test_cli_trains_and_exports(refs, tmp_path, capsys):
    run = tmp_path / "run"
    rc = main(["style", "train", "--references", str(refs), "--out", str(run), "--epochs", "1", "--max-steps", "5", "--channels", "4,4", "--hidden", "4", "--threads", "1", "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    summary = json.loads(capsys.readouterr().out)
    assert summary["steps"] == 5 and summary["parameters"] == parameters(StyleNet(ModelConfig(styles=["side", "rise"], channels=(4, 4), hidden=4)))
    rc = main(["style", "export", str(run), "--out", str(tmp_path / "model"), "--references", str(refs)])
    assert rc == 0, capsys.readouterr().err
    out = json.loads(capsys.readouterr().out)
    assert out["parity"]["inputs"] == "references" and (tmp_path / "model" / MODEL_PT).exists()
    rc = main(["style", "train", "--references", str(refs), "--out", str(tmp_path / "x"), "--style", "pan", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "gait-train style train: --style: unknown style 'pan'" in err, err


def test_bad_reference_folders_name_the_file(refs, tmp_path):
    with pytest.raises(FileNotFoundError, match=r"empty.references\.json: no such file"):
        load_references(tmp_path / "empty")
    folder = write_folder(tmp_path / "shape", REFS[:2])
    np.save(folder / "r0001.features.npy", np.zeros((36, 18, 40, 20), np.float32))
    with pytest.raises(ReferenceFolderError, match=r"r0001\.features\.npy: shape \(36, 18, 40, 20\), expected \(36, 18, 20, 40\)"):
        load_references(folder)
    np.save(folder / "r0001.features.npy", np.zeros((36, 18, 20, 40), np.float64))
    with pytest.raises(ReferenceFolderError, match=r"r0001\.features\.npy: dtype float64, expected float32"):
        load_references(folder)
    folder = write_folder(tmp_path / "style", REFS[:2])
    doc = json.loads((folder / "references.json").read_text())
    doc["styles"] = ["side", "pan"]
    (folder / "references.json").write_text(json.dumps(doc))
    with pytest.raises(ReferenceFolderError, match=r"references\.json: unknown style 'pan' in styles"):
        load_references(folder)
    doc["styles"] = ["side"]
    doc["references"][1]["style"] = "rise"
    (folder / "references.json").write_text(json.dumps(doc))
    with pytest.raises(ReferenceFolderError, match=r"references\.json: reference r0001: style 'rise' is not in the folder's styles"):
        load_references(folder)
    (folder / "r0000.step.npy").unlink()
    doc["references"] = doc["references"][:1]
    (folder / "references.json").write_text(json.dumps(doc))
    with pytest.raises(ReferenceFolderError, match=r"r0000\.step\.npy: no such file"):
        load_references(folder)
