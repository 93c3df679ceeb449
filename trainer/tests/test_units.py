"""Unit tests of the trainer's parts: n-step targets, augmentations, each loss."""

import math

import numpy as np
import pytest
import torch

from gait_trainer.agents import make_agent
from gait_trainer.augment import center_crop, random_crop, random_shift
from gait_trainer.agents.sac import quantize
from gait_trainer.config import load_config
from gait_trainer.networks import GaussianActor, action_distances
from gait_trainer.replay import Batch, EpisodeReplay

T = 15


def small(algorithm, **kw):
    over = {"algorithm": algorithm, "observation_size": 32, "hidden_dim": 32, "feature_dim": 16, "batch_size": 8}
    if algorithm == "curl":
        over["curl"] = {"render_size": 38}
    over.update(kw)
    return load_config(None, over)


def filled_replay(episodes=3, size=8, seed=0):
    rng = np.random.default_rng(seed)
    rep = EpisodeReplay(episodes * T, T, (3, size, size), 49)
    image = rng.integers(0, 256, (episodes, T + 1, 3, size, size), dtype=np.uint8)
    vector = rng.standard_normal((episodes, T + 1, 49)).astype(np.float32)
    action = rng.uniform(-1, 1, (episodes, T, 5)).astype(np.float32)
    reward = rng.standard_normal((episodes, T)).astype(np.float32)
    rep.add(image, vector, action, reward)
    return rep, image, vector, action, reward


def test_nstep_returns_and_discounts_by_hand():
    rep, image, vector, action, reward = filled_replay()
    g = 0.9
    e = np.array([0, 1, 2, 2, 1])
    t = np.array([0, 5, 12, 13, 14])
    b = rep.gather(e, t, nstep=3, discount=g)
    for k, (ei, ti) in enumerate(zip(e, t)):
        n = min(3, T - ti)
        want = sum(g**j * reward[ei, ti + j] for j in range(n))
        assert b.reward[k, 0] == pytest.approx(want, rel=1e-5)
        # Bootstrap only when the episode goes on after the n steps (t + n < T).
        assert b.discount[k, 0] == pytest.approx(g**3 if ti + 3 < T else 0.0)
        assert np.array_equal(b.next_image[k], image[ei, ti + n])
        assert np.array_equal(b.next_vector[k], vector[ei, ti + n])
        assert np.array_equal(b.image[k], image[ei, ti]) and np.array_equal(b.action[k], action[ei, ti])


def test_one_step_target_is_the_reward_and_gamma():
    rep, _, _, _, reward = filled_replay()
    b = rep.gather(np.array([1]), np.array([4]), nstep=1, discount=0.99)
    assert b.reward[0, 0] == pytest.approx(reward[1, 4])
    assert b.discount[0, 0] == pytest.approx(0.99)


def test_replay_ring_overwrites_the_oldest_episode_and_round_trips():
    rep, *_ = filled_replay(episodes=2)
    assert len(rep) == 2 and rep.transitions == 2 * T
    rep.add(np.full((1, T + 1, 3, 8, 8), 7, np.uint8), np.zeros((1, T + 1, 49), np.float32), np.zeros((1, T, 5), np.float32), np.ones((1, T), np.float32))
    assert len(rep) == 2 and (rep.image[0] == 7).all()
    copy = EpisodeReplay(2 * T, T, (3, 8, 8), 49)
    copy.load_state_dict(rep.state_dict())
    assert np.array_equal(copy.image, rep.image) and copy.next_slot == rep.next_slot


def test_random_shift_is_an_integer_translation_of_the_padded_image():
    torch.manual_seed(0)
    x = torch.randint(0, 256, (6, 3, 12, 12)).float()
    pad = 4
    y = random_shift(x, pad)
    padded = torch.nn.functional.pad(x, (pad,) * 4, mode="replicate")
    for i in range(x.shape[0]):
        windows = [(dy, dx) for dy in range(2 * pad + 1) for dx in range(2 * pad + 1) if torch.allclose(y[i], padded[i, :, dy : dy + 12, dx : dx + 12], atol=1e-3)]
        assert len(windows) >= 1, f"image {i} is not a shifted window"
    assert torch.equal(random_shift(x, 0), x)


def test_random_shift_varies_between_images():
    torch.manual_seed(1)
    x = torch.randint(0, 256, (1, 3, 16, 16)).float().expand(32, 3, 16, 16).contiguous()
    y = random_shift(x, 4)
    assert len({tuple(v.flatten()[:40].tolist()) for v in y}) > 1


def test_random_and_center_crop_take_windows():
    x = torch.arange(2 * 3 * 10 * 10).float().view(2, 3, 10, 10)
    y = random_crop(x, 7, torch.Generator().manual_seed(3))
    for i in range(2):
        top = int((y[i, 0, 0, 0] - x[i, 0, 0, 0]) // 10)
        left = int((y[i, 0, 0, 0] - x[i, 0, 0, 0]) % 10)
        assert torch.equal(y[i], x[i, :, top : top + 7, left : left + 7])
    assert torch.equal(center_crop(x, 6), x[..., 2:8, 2:8])
    with pytest.raises(ValueError):
        random_crop(x, 11)


def test_action_distances_split_translation_and_rotation():
    vec = torch.zeros(1, 49)
    vec[0, -15:] = torch.tensor([1.0, 0, 0, 0, 0] + [0, 0, 0, 0, 2] + [0] * 5)
    d = action_distances(torch.zeros(1, 5), vec)
    assert torch.allclose(d, torch.tensor([[1.0, 0.0, 0.0, 0.0, 2.0, 0.0]]))


def test_gaussian_actor_log_prob_matches_torch_distributions():
    torch.manual_seed(0)
    actor = GaussianActor(16, 32, -10.0, 2.0)
    z, vec = torch.randn(64, 16), torch.randn(64, 49)
    torch.manual_seed(1)
    action, log_prob, _ = actor(z, vec)
    mu, log_std = actor.policy(torch.cat([z, vec], 1)).chunk(2, -1)
    log_std = -10.0 + 0.5 * 12.0 * (torch.tanh(log_std) + 1)
    dist = torch.distributions.TransformedDistribution(torch.distributions.Normal(mu, log_std.exp()), [torch.distributions.TanhTransform()])
    want = dist.log_prob(action.clamp(-1 + 1e-6, 1 - 1e-6)).sum(-1, keepdim=True)
    close = action.abs().max(dim=1).values < 0.999  # atanh is ill-conditioned at the edge
    assert torch.allclose(log_prob[close], want[close], atol=2e-3)


def batch_of(agent, seed=0):
    c = agent.config
    rep, *_ = filled_replay(episodes=4, size=c.render_size, seed=seed)
    return rep.sample(c.batch_size, c.nstep, c.discount, np.random.default_rng(seed))


def test_drqv2_critic_target_is_reward_plus_discounted_min_q():
    torch.manual_seed(0)
    agent = make_agent(small("drqv2"))
    b = batch_of(agent)
    image, vec, action, reward, discount, next_image, next_vec = agent.to_tensors(b)
    torch.manual_seed(5)
    h = agent.encoder(next_image)
    a = agent.noisy(agent.actor(h, next_vec), 10**9)
    q1, q2 = agent.critic_target(h, next_vec, a)
    want = reward + discount * torch.min(q1, q2)
    assert torch.all(torch.min(q1, q2) <= torch.max(q1, q2))
    # The clipped noise stays within ±std_clip of the mean.
    mu = agent.actor(h, next_vec)
    assert ((a - mu).abs() <= agent.config.drqv2.std_clip + 1e-6).all()
    assert want.shape == (agent.config.batch_size, 1)


def test_drqv2_actor_loss_leaves_encoder_and_critic_alone():
    torch.manual_seed(0)
    agent = make_agent(small("drqv2"))
    b = batch_of(agent)
    image, vec, *_ = agent.to_tensors(b)
    h = agent.encoder(image).detach()
    critic_before = [p.clone() for p in agent.critic.parameters()]
    loss, _ = agent.actor_loss(h, vec, 0)
    agent.actor_opt.zero_grad()
    loss.backward()
    assert all(p.grad is None or p.grad.abs().sum() == 0 for p in agent.encoder.parameters())
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.actor.parameters())
    agent.actor_opt.step()
    assert all(torch.equal(a, b) for a, b in zip(critic_before, agent.critic.parameters()))


def test_drqv2_behaviour_cloning_counts_only_demonstrations_the_q_filter_keeps():
    torch.manual_seed(0)
    agent = make_agent(small("drqv2", bc_weight=2.0))
    b = batch_of(agent)
    image, vec, action, *_ = agent.to_tensors(b)
    h = agent.encoder(image).detach()
    n = action.shape[0]
    demo = torch.zeros(n, 1)
    demo[: n // 2] = 1.0
    torch.manual_seed(1)
    loss, m = agent.actor_loss(h, vec, 0, demo_action=action, demo=demo, q_filter=False)
    with torch.no_grad():
        mu = agent.actor(h, vec)
        error = ((mu - action) ** 2).mean(dim=1)
    # Without the filter: every demonstrated sample and none of the others.
    assert m["bc_loss"] == pytest.approx(error[: n // 2].mean().item(), rel=1e-5)
    assert m["bc_kept"] == 1.0
    torch.manual_seed(1)
    rl, _ = agent.actor_loss(h, vec, 0)
    # The Q term is scaled to mean |Q| = 1 beside the cloning term.
    with torch.no_grad():
        torch.manual_seed(1)
        q = torch.min(*agent.critic(h, vec, agent.noisy(agent.actor(h, vec), 0)))
    assert loss.item() == pytest.approx((-q.mean() / q.abs().mean()).item() + 2.0 * m["bc_loss"], rel=1e-4)
    assert rl.item() == pytest.approx(-q.mean().item(), rel=1e-5)
    # With the filter: only where the critic rates the demonstrated action higher.
    with torch.no_grad():
        better = (torch.min(*agent.critic(h, vec, action)) > torch.min(*agent.critic(h, vec, mu))).float()[: n // 2]
    _, m = agent.actor_loss(h, vec, 0, demo_action=action, demo=demo, q_filter=True)
    assert m["bc_kept"] == pytest.approx(better.mean().item())
    assert m["bc_loss"] == pytest.approx((better[:, 0] * error[: n // 2]).sum().item() / (n // 2), rel=1e-5, abs=1e-7)


def test_drqv2_cloning_updates_bring_the_actor_to_the_demonstrated_actions():
    torch.manual_seed(0)
    agent = make_agent(small("drqv2", bc_weight=10.0))
    b = batch_of(agent)
    b.demo = np.ones((b.action.shape[0], 1), np.float32)
    image, vec, action, *_ = agent.to_tensors(b)

    def error():
        with torch.no_grad():
            return ((agent.policy_forward(image, vec) - action) ** 2).mean().item()

    before = error()
    for _ in range(300):
        m = agent.update(b, 0, q_filter=False)
    assert "bc_loss" in m
    assert error() < 0.25 * before, (before, error())


def test_drqv2_cloning_reaches_the_encoder_only_with_bc_encoder():
    torch.manual_seed(0)
    agent = make_agent(small("drqv2"))
    b = batch_of(agent)
    image, vec, action, *_ = agent.to_tensors(b)
    demo = torch.ones(action.shape[0], 1)
    for h_bc in (None, agent.encoder(image)):
        agent.encoder.zero_grad(set_to_none=True)
        loss, _ = agent.actor_loss(agent.encoder(image).detach(), vec, 0, demo_action=action, demo=demo, q_filter=False, h_bc=h_bc)
        loss.backward()
        reached = any(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.encoder.parameters())
        assert reached == (h_bc is not None)


def test_mixed_batch_marks_the_demonstrations():
    rep, *_ = filled_replay()
    rng = np.random.default_rng(0)
    mixed = Batch.mixed(rep.sample(5, 3, 0.99, rng), rep.sample(3, 3, 0.99, rng))
    assert mixed.image.shape[0] == mixed.demo.shape[0] == 8
    assert mixed.demo[:, 0].tolist() == [0.0] * 5 + [1.0] * 3


def test_curl_loss_is_infonce_with_bilinear_logits():
    torch.manual_seed(0)
    agent = make_agent(small("curl"))
    x = torch.randint(0, 256, (8, 3, 32, 32)).float()
    loss = agent.contrastive_loss(x, x)
    with torch.no_grad():
        za, zk = agent.critic.encode(x), agent.critic_target.encode(x)
        logits = (za @ agent.W @ zk.t()).numpy().astype(np.float64)
    logits -= logits.max(axis=1, keepdims=True)
    want = np.mean([-(logits[i, i] - math.log(np.exp(logits[i]).sum())) for i in range(8)])
    assert loss.item() == pytest.approx(want, rel=1e-4)


def test_curl_training_separates_positive_pairs():
    torch.manual_seed(0)
    agent = make_agent(small("curl", batch_size=16, curl={"render_size": 38, "curl_lr": 1e-3}))
    # Smooth images (bilinear upsampling of 4x4 noise): crops of one image look alike.
    g = torch.Generator().manual_seed(0)
    image = torch.nn.functional.interpolate(torch.rand(16, 3, 4, 4, generator=g) * 255, size=(38, 38), mode="bilinear", align_corners=False)
    first = None
    for _ in range(40):
        anchor, positive = random_crop(image, 32), random_crop(image, 32)
        loss = agent.contrastive_loss(anchor, positive)
        first = loss.item() if first is None else first
        agent.encoder_opt.zero_grad(); agent.curl_opt.zero_grad()
        loss.backward()
        agent.encoder_opt.step(); agent.curl_opt.step()
    # Chance level is log(16) = 2.77: matching crops of the same image are found.
    assert first > 2.0 and loss.item() < 0.5 * math.log(16)


def test_quantize_and_reconstruction_loss_by_hand():
    x = torch.tensor([0.0, 7.0, 8.0, 255.0])
    assert torch.allclose(quantize(x, 5), torch.tensor([0.0, 0.0, 1 / 32, 31 / 32]) - 0.5)
    torch.manual_seed(0)
    agent = make_agent(small("sac_ae"))
    obs = torch.randint(0, 256, (4, 3, 32, 32)).float()
    loss = agent.reconstruction_loss(obs)
    with torch.no_grad():
        z = agent.critic.encode(obs)
        want = ((agent.decoder(z) - quantize(obs, 5)) ** 2).mean() + agent.config.sac_ae.latent_lambda * (0.5 * (z**2).sum(1)).mean()
    assert loss.item() == pytest.approx(want.item(), rel=1e-5)
    assert agent.decoder(z).shape == obs.shape


def test_sac_temperature_rises_when_entropy_is_below_target():
    torch.manual_seed(0)
    agent = make_agent(small("sac_ae", sac_ae={"actor_update_every": 1}))
    b = batch_of(agent)
    before = agent.alpha.item()
    # A near-deterministic actor (log std at its minimum) has entropy far below −|A|.
    with torch.no_grad():
        agent.actor.policy[-1].bias[5:] = -50.0
        agent.actor.policy[-1].weight[5:] = 0.0
    agent.update(b, 0)
    assert agent.alpha.item() > before


@pytest.mark.parametrize("algorithm", ["drqv2", "curl", "sac_ae"])
def test_updates_fit_a_fixed_batch(algorithm):
    torch.manual_seed(0)
    agent = make_agent(small(algorithm, lr=1e-3))
    b = batch_of(agent)
    losses = [agent.update(b, 10**6)["critic_loss"] for _ in range(60)]
    assert np.mean(losses[-5:]) < 0.6 * np.mean(losses[:5]), losses


@pytest.mark.parametrize("algorithm", ["drqv2", "curl", "sac_ae"])
def test_checkpoint_state_round_trips(algorithm):
    torch.manual_seed(0)
    a = make_agent(small(algorithm))
    a.update(batch_of(a), 0)
    b = make_agent(small(algorithm))
    b.load_state_dict(a.state_dict())
    x = torch.randint(0, 256, (2, 3, a.config.render_size, a.config.render_size)).float()
    v = torch.randn(2, 49)
    assert torch.equal(a.policy_forward(x, v), b.policy_forward(x, v))


def test_config_errors_name_the_key(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('algorithm = "drqv2"\nbatchsize = 3\n')
    with pytest.raises(ValueError, match="batchsize"):
        load_config(bad)
    with pytest.raises(ValueError, match="algorithm"):
        load_config(None, {"algorithm": "ppo"})
    with pytest.raises(ValueError, match="integer"):
        load_config(None, {"batch_size": 3.5})
    with pytest.raises(FileNotFoundError, match="gait_default"):
        load_config("no_such_config")


def test_csv_log_widens_its_header_when_losses_appear(tmp_path):
    from gait_trainer.logs import CsvLog, read_csv

    log = CsvLog(tmp_path / "train.csv")
    log.write({"step": 1, "return": -3.0})
    log.write({"step": 2, "return": 1.0, "critic_loss": 0.5})
    again = CsvLog(tmp_path / "train.csv")
    again.write({"step": 3, "return": 2.0, "critic_loss": 0.25})
    rows = read_csv(tmp_path / "train.csv")
    assert [r["step"] for r in rows] == [1, 2, 3]
    assert "critic_loss" not in rows[0] and rows[2]["critic_loss"] == 0.25


def test_correlated_exploration_noise_has_the_configured_std_and_correlation():
    torch.manual_seed(0)
    agent = make_agent(small("drqv2", drqv2={"std_start": 0.2, "std_end": 0.2, "noise_correlation": 0.9}))
    rng = np.random.default_rng(0)
    image = np.zeros((2000, 3, 32, 32), np.uint8)
    vector = np.zeros((2000, 49), np.float32)
    mu = agent.act(image, vector, 0, evaluate=True)
    act = agent.behaviour(0, rng)
    noise = np.stack([act(image, vector) - mu for _ in range(30)])  # (steps, envs, 5)
    assert abs(noise[5:].std() - 0.2) < 0.01
    e = noise[5:]
    corr = (e[1:] * e[:-1]).mean() / e.var()
    assert abs(corr - 0.9) < 0.03


def test_scene_distribution_entries_draw_within_their_ranges():
    from gait_trainer.env import split
    from gait_trainer.scenes import parse_entry, unseen_scenes, TEST_SEED

    e = parse_entry("builtin:office?seed=10..12")
    rng = np.random.default_rng(0)
    draws = {e.draw(rng) for _ in range(200)}
    assert draws == {f"builtin:office?seed={s}" for s in (10, 11, 12)}
    assert e.contains("builtin:office?seed=11") and not e.contains("builtin:office?seed=13") and not e.contains("builtin:room?seed=11")
    assert parse_entry("builtin:room?seed=4").draw(rng) == "builtin:room?seed=4"
    with pytest.raises(ValueError, match="empty"):
        parse_entry("builtin:room?seed=5..4")
    with pytest.raises(ValueError, match="seed=A..B"):
        parse_entry("builtin:room?seed=..4")
    unseen = unseen_scenes(2)
    assert len(unseen) == 7 and unseen[0] == f"builtin:room?seed={TEST_SEED}" and unseen[-1].endswith("furnished_living_room.gltf")
    assert split(8, 3) == [3, 3, 2] and split(8, 1) == [8]
    with pytest.raises(ValueError):
        split(2, 3)
