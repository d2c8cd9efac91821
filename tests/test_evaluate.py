"""`exorl evaluate` end to end on a checkpoint trained here, its baseline controller and its errors."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import exorl
from exorl import _core, cli, plots
from exorl.ppo import OnPolicyRunner, PPOConfig, save_checkpoint
from exorl.ppo.models import ActorCritic
from exorl.ppo.normalizer import ObsNormalizer

#: Env of the tiny training: residual actions limited to ±0.02 rad, so that even a barely trained
#: policy tracks the reference and the episode runs its whole cycle.
TRAIN_ENV = {"action_mode": "residual", "episode_cycles": 1, "action.residual_range": [0.02, 0.02, 0.02, 0.002]}

SUMMARY_KEYS = (
    "episodes", "seed", "config", "controller", "fall_rate", "cop_in_region_fraction", "reward_mean",
    "reward_terms_mean", "reward_per_cycle", "reward_per_cycle_mean", "peak_abs_torque",
    "rms_tracking_error", "peak_perturbation_force", "peak_strap_force", "cop_lateral_symmetry",
    "cop_loaded_fraction", "episode_length_steps", "stable_region", "foot_travel",
)


def write_run_config(folder: Path, config: str, overrides: dict) -> None:
    """The run folder's config.toml as `exorl train` writes it: [run], [ppo.env], [env.*]."""
    env = exorl.make_vec(config, num_envs=1, seed=0, **overrides)
    resolved = re.sub(r"^\[(.+)\]$", r"[env.\1]", env.config_toml, flags=re.M)
    env.close()
    ppo_env = "\n".join(f"{json.dumps(k)} = {json.dumps(v)}" for k, v in overrides.items())
    (folder / "config.toml").write_text(f'[run]\nconfig = "{config}"\n\n[ppo.env]\n{ppo_env}\n\n{resolved}')


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real (very short) PPO training with the runner on case1: 1,024 samples, ~3 s."""
    out = tmp_path_factory.mktemp("run")
    env = exorl.make_vec("case1", num_envs=4, seed=0, **TRAIN_ENV)
    cfg = PPOConfig(num_envs=4, total_steps=1024, rollout_size=256, minibatch_size=64, num_epochs=2,
                    actor_hidden=(64, 64), critic_hidden=(64, 64), learning_rate=1e-3, lr_schedule="constant")
    result = OnPolicyRunner(env, cfg, out, progress=False).learn()
    env.close()
    write_run_config(out, "case1", TRAIN_ENV)
    return Path(result["checkpoint"])


@pytest.fixture(scope="module")
def evaluated(checkpoint: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("eval")
    rc = cli.main(["evaluate", "--checkpoint", str(checkpoint), "--envs", "3", "--cycles", "1",
                   "--randomization", "none", "--out", str(out), "--no-progress"])
    assert rc == 0
    return out


def _numbers(x, path="summary"):
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _numbers(v, f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _numbers(v, f"{path}[{i}]")
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield path, x


def test_summary_has_every_key_with_finite_values(evaluated: Path) -> None:
    s = json.loads((evaluated / "summary.json").read_text())
    assert set(SUMMARY_KEYS) <= set(s)
    bad = [p for p, v in _numbers(s) if not math.isfinite(v)]
    assert not bad, bad
    joints = exorl.model_info("case1")["joint_names"]
    assert s["episodes"] == 3 and s["controller"] == "policy" and s["config"] == "case1"
    assert 0.0 <= s["fall_rate"] <= 1.0
    assert set(s["cop_in_region_fraction"]) == {"left", "right", "both"}
    assert set(s["reward_terms_mean"]) == set(exorl.REWARD_TERMS)
    assert np.array(s["reward_per_cycle"]).shape == (3, 1)
    for part in ("first_cycle", "overall"):
        assert set(s["peak_abs_torque"][part]["max"]) == set(joints)
    assert set(s["rms_tracking_error"]) == set(joints)
    assert set(s["peak_perturbation_force"]) == set(s["peak_strap_force"]) == set(_core.FORCE_BODIES)
    # No pushes: friction holds the feet where they were put down. The sole centres move by the pads'
    # shear and squeeze and by a foot rocking on its pads: a millimetre or so, far below a slide's 5 cm.
    assert 0.0 <= s["foot_travel"]["slide_m"]["max"] < 2e-3
    assert abs(s["foot_travel"]["rise_m"]["max"]) < 5e-3
    # The interface of the training env (from the run folder) is applied: residual, ±0.02 rad.
    assert s["overrides"]["action.mode"] == "residual"
    assert s["overrides"]["action.residual_range"] == pytest.approx([0.02, 0.02, 0.02, 0.002])


def test_figures_exist_and_are_not_trivial(evaluated: Path) -> None:
    import matplotlib.image as mpimg

    for name in plots.FIGURES:
        path = evaluated / name
        assert path.is_file(), name
        assert path.stat().st_size > 10_000, name
        rgb = (mpimg.imread(path)[..., :3] * 255).astype(np.uint32)
        colours = np.unique(rgb[..., 0] << 16 | rgb[..., 1] << 8 | rgb[..., 2])
        assert len(colours) > 20, f"{name} is (nearly) a single colour"


def test_mcap_reads_back_with_topics_schemas_and_counts(evaluated: Path) -> None:
    from mcap.reader import make_reader

    steps = json.loads((evaluated / "summary.json").read_text())["episode_length_steps"][0]
    assert steps > 0
    with open(evaluated / "rollout.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) == set(_core.MCAP_TOPICS)
        counts = summary.statistics.channel_message_counts
        for topic, ch in channels.items():
            schema = summary.schemas[ch.schema_id]
            assert schema.name == _core.MCAP_TOPICS[topic] and schema.encoding == "jsonschema"
            assert json.loads(schema.data)["title"] == schema.name
            assert ch.message_encoding == "json"
            assert counts[ch.id] == (1 if topic in _core.MCAP_ONCE else steps), topic
        first = {}
        for _, ch, msg in reader.iter_messages():
            first.setdefault(ch.topic, json.loads(msg.data))
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    info = exorl.model_info("case1")
    assert set(first["/joint_states"]["torque"]) == set(info["joint_names"])
    assert [t["child_frame_id"] for t in first["/tf"]["transforms"]] == info["link_names"]
    model = {e["id"]: e for e in first["/scene/model"]["entities"]}
    assert {f"link/{n}" for n in info["link_names"]} <= set(model)
    assert model["link/thigh_l"]["cylinders"] and model["link/pelvis"]["cubes"] and model["link/foot_l"]["spheres"]
    forces = {e["id"]: e for e in first["/scene/forces"]["entities"]}
    assert len(forces["sensor_forces"]["arrows"]) > 0
    assert json.loads(meta["exorl.evaluation"]["controller"]) == "policy"


def test_the_foxglove_layout_shows_the_recording(evaluated: Path) -> None:
    """docs/foxglove/exorl-layout.json: every panel of its mosaic configured, the 3D panel on the
    recorded scene topics, and the plots of fields the recording holds with S's bounds (the presets'
    ``stable_region``) as reference lines."""
    from mcap.reader import make_reader

    layout = json.loads((Path(__file__).parents[1] / "docs" / "foxglove" / "exorl-layout.json").read_text())
    panels = layout["configById"]

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
    (view,) = [c for p, c in panels.items() if p.startswith("3D!")]
    assert set(view["topics"]) <= set(_core.MCAP_TOPICS) and view["followTf"] == "world"
    with open(evaluated / "rollout.mcap", "rb") as f:
        cop = json.loads(next(m for _, _, m in make_reader(f).iter_messages(topics=["/cop"])).data)
    region = exorl.resolve_config("case1")["stable_region"]
    plots = {p: c for p, c in panels.items() if p.startswith("Plot!")}
    assert plots
    for config in plots.values():
        fields = [s["value"] for s in config["paths"] if s["value"].startswith("/")]
        lines = sorted(float(s["value"]) for s in config["paths"] if not s["value"].startswith("/"))
        axes = {f.rsplit(".", 1)[1] for f in fields}
        assert len(axes) == 1 and {f.split(".")[1] for f in fields} == set(exorl.config.FEET), fields
        for f in fields:
            assert f.split(".")[0] == "/cop" and isinstance(cop[f.split(".")[1]][f.split(".")[2]], float), f
        half = region[axes.pop()] / 2
        assert lines == pytest.approx([-half, half]), config


def test_mcap_shows_the_human_beside_the_exoskeleton(tmp_path: Path) -> None:
    """A tiny Case 3 PD-reference evaluation: every ``/tf`` message carries each human link with a
    finite position and a unit quaternion, the human pelvis within the slide's travel (0.15 m) of the
    exoskeleton's pelvis, and ``/scene/model`` draws every human segment in its own frame."""
    from mcap.reader import make_reader

    rc = cli.main(["evaluate", "--controller", "pd-reference", "--config", "case3", "--envs", "1", "--cycles", "1",
                   "--randomization", "none", "--out", str(tmp_path), "--no-progress", "--no-figures"])
    assert rc == 0
    human = list(exorl.model_info("case3")["human_link_names"])
    assert len(human) == 7 and "human_pelvis" in human
    with open(tmp_path / "rollout.mcap", "rb") as f:
        messages = [(ch.topic, json.loads(m.data)) for _, ch, m in make_reader(f).iter_messages(topics=["/tf", "/scene/model"])]
    transforms = [{t["child_frame_id"]: t for t in m["transforms"]} for topic, m in messages if topic == "/tf"]
    assert transforms
    for frames in transforms:
        assert set(human) <= set(frames)
        for name in human:
            p, q = frames[name]["translation"], frames[name]["rotation"]
            assert all(math.isfinite(v) for v in (*p.values(), *q.values())), name
            assert abs(math.sqrt(sum(v * v for v in q.values())) - 1.0) < 1e-3, name
        hp, ep = (np.array([frames[n]["translation"][a] for a in "xyz"]) for n in ("human_pelvis", "pelvis"))
        assert np.linalg.norm(hp - ep) < 0.15
    scene = next(m for topic, m in messages if topic == "/scene/model")
    entities = {e["id"]: e for e in scene["entities"]}
    for name in human:
        e = entities[f"link/{name}"]
        assert e["frame_id"] == name and e["frame_locked"] and (e["cubes"] or e["cylinders"]), name


def test_pd_reference_needs_no_checkpoint(tmp_path: Path) -> None:
    rc = cli.main(["evaluate", "--controller", "pd-reference", "--config", "case2", "--envs", "2",
                   "--cycles", "1", "--perturbation-scale", "1.75", "--out", str(tmp_path),
                   "--no-progress", "--no-mcap", "--no-figures"])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["controller"] == "pd-reference" and s["checkpoint"] is None
    assert s["perturbation_scale"] == 1.75 and s["overrides"]["action_mode"] == "residual"
    assert s["peak_perturbation_force"]["pelvis"] > 0


def _error(capsys: pytest.CaptureFixture, argv: list[str]) -> str:
    assert cli.main(argv) == 2
    return capsys.readouterr().err


def test_missing_checkpoint_fails_cleanly(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    err = _error(capsys, ["evaluate", "--checkpoint", str(tmp_path / "model_000001.pt"), "--out", str(tmp_path)])
    assert "no checkpoint" in err and "Traceback" not in err
    err = _error(capsys, ["evaluate", "--out", str(tmp_path)])
    assert "--checkpoint is required" in err


def test_other_observation_size_fails_with_both_sizes(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    cfg = PPOConfig(num_envs=1, rollout_size=8, minibatch_size=8, actor_hidden=(8,), critic_hidden=(8,))
    path = save_checkpoint(tmp_path / "model_000001.pt", {
        "model": ActorCritic(100, 8, (8,), (8,)).state_dict(), "obs_normalizer": ObsNormalizer(100).state_dict(),
        "config": cfg.to_dict(), "obs_dim": 100, "action_dim": 8})
    err = _error(capsys, ["evaluate", "--checkpoint", str(path), "--out", str(tmp_path)])
    assert "100 observations" in err and "150 observations" in err


def test_other_env_config_fails_naming_the_key(checkpoint: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    err = _error(capsys, ["evaluate", "--checkpoint", str(checkpoint), "--config", "case3", "--envs", "1",
                          "--out", str(tmp_path)])
    assert "human.enabled" in err and "trained with False" in err


def test_policy_is_evaluated_on_its_training_motion(checkpoint: Path, tmp_path: Path) -> None:
    # The same weights in a run folder that says it trained on `stand`: evaluate squats it only
    # when told to (`--motion`), and its knee peaks at about half the squat's (8 against 15 N·m,
    # the standing peak being the first steps' settling).
    run = tmp_path / "run"
    run.mkdir()
    (run / checkpoint.name).write_bytes(checkpoint.read_bytes())
    write_run_config(run, "case1", TRAIN_ENV | {"motion": "stand"})
    knee = {}
    for motion in (None, "squat"):
        out = tmp_path / str(motion)
        argv = ["evaluate", "--checkpoint", str(run / checkpoint.name), "--envs", "1", "--cycles", "1",
                "--randomization", "none", "--out", str(out), "--no-progress", "--no-mcap", "--no-figures"]
        assert cli.main(argv + (["--motion", motion] if motion else [])) == 0
        s = json.loads((out / "summary.json").read_text())
        assert s["overrides"]["motion"] == (motion or "stand")
        knee[motion] = s["peak_abs_torque"]["overall"]["max"]["knee_l"]
    assert knee[None] < 0.6 * knee["squat"], knee


def test_weak_motors_fall_by_height_and_each_fall_is_listed_with_its_draw() -> None:
    # Motors at 5 % of their 100 N m limit hold the straight stance (little knee moment) but not
    # the descent (~20 N m at the knee): every env's pelvis sinks out of its height band mid-squat.
    # Saturated all the way down, no joint applies more than its (drawn) limit in any physics step.
    from exorl.rollout import collect
    from exorl.statistics import summarize

    kw = dict(randomization="train", rsi=False, episode_cycles=1, action_mode="residual", **{"pd.torque_scale": 0.05})
    env = exorl.make_vec("case1", num_envs=3, seed=1, **kw)
    r = collect(env, lambda obs: np.zeros((obs.shape[0], 8), np.float32), 1, env.episode_steps, 30.0, progress=False)
    env.close()
    info = exorl.model_info("case1")
    s = summarize(r, {"lateral": 0.07, "forward": 0.11}, list(info["joint_names"]))
    # each env's limit is its drawn strength times 5 % of the URDF's 100 N m
    np.testing.assert_allclose(r.draws["motor_limit"], 5.0 * r.draws["strength"], rtol=1e-6)
    assert s["motor_limit"]["largest_ratio"] > 0.99, "the descent saturates the knees"
    assert s["motor_limit"]["steps_over_fraction"] == 0.0, s["motor_limit"]
    assert s["falls"] == 3 and s["falls_by_reason"]["height"] == 3
    assert sum(s["falls_by_reason"].values()) == s["falls"]
    for f in s["fallen"]:
        assert f["reason"] == "height"
        assert 0.5 < f["time_s"] < 3.5, f  # during the descent, not at the first step
        assert 0.8 <= f["friction"] <= 1.6 and 0.8 <= f["weakest_strength"] <= 1.2
        assert f["weakest_strength"] == min(f["strength"].values())


def test_tip_direction_names_the_support_edges_the_cop_is_on() -> None:
    from exorl.statistics import TIP_DIRECTIONS, tip_direction

    support = np.array([[0.9, 0.5], [-0.7, 0.2], [0.3, 0.95], [0.1, -0.99], [0.8, 0.9], [-0.98, -0.76],
                        [0.2, 0.3], [0.9, 0.9]])
    loaded = np.array([[True, True], [True, False], [False, True], [True, True], [True, False], [False, True],
                       [True, True], [False, False]])
    names = [TIP_DIRECTIONS[i] for i in tip_direction(support, loaded)]
    assert names == ["left", "right", "forward", "backward", "forward-left", "backward-right", "forward", "airborne"]


def test_leaning_the_other_way_tips_over_the_other_edge() -> None:
    # Ankle targets of +-0.3 rad lean the straight exoskeleton ~17 deg about its ankles, carrying its
    # centre of mass (0.6 m up) ~17 cm past the toes or the heels (10 cm from the sole centre): it
    # tips over that edge, where the whole-system CoP sits when a foot has risen.
    from exorl.rollout import collect
    from exorl.statistics import TIP_DIRECTIONS, fall_directions

    env = exorl.make_vec("case1", num_envs=2, seed=0, motion="stand", randomization="none", rsi=False,
                         episode_cycles=1, action_mode="absolute")
    lean = np.zeros((2, 8), np.float32)
    lean[0, [2, 6]] = 0.3
    lean[1, [2, 6]] = -0.3
    r = collect(env, lambda obs: lean, 0, env.episode_steps, 30.0, progress=False)
    env.close()
    assert r.fell.all(), r.fall_reason
    names = [TIP_DIRECTIONS[d] for d in fall_directions(r)]
    assert sorted(names) == ["backward", "forward"], names
    # The core's CoP-in-S flag: the foot bears load and its CoP lies in the 7 x 11 cm rectangle
    # (here both ways: in S while standing, out of it at the toes or heels as it tips).
    inside = r.cop_loaded & (np.abs(r.cop[..., 0]) <= 0.035) & (np.abs(r.cop[..., 1]) <= 0.055)
    lived = r.alive[..., None]
    assert np.array_equal(r.cop_in_region, inside)
    assert (r.cop_in_region & lived).any() and (r.cop_loaded & ~r.cop_in_region & lived).any()
    last = r.length - 1
    for i in range(2):
        lateral, forward = r.support_cop[last[i], i]
        assert abs(forward) > 0.9 and abs(lateral) < 0.5, r.support_cop[last[i], i]


def test_the_cop_leaves_s_after_a_push_and_comes_back_before_the_next() -> None:
    # Case 2's pushes (up to 200 N on the waist, 100 N on each thigh and shank, 25 ms every 0.5 s)
    # under plain PD: the force is there at the first control step after the push began and gone
    # (20 ms decay) by 200 ms; the feet's CoPs leave S in the push's wake and return before the next.
    from exorl.rollout import collect
    from exorl.statistics import push_recovery

    conditions = dict(randomization="none", rsi=False, episode_cycles=1, action_mode="residual")
    env = exorl.make_vec("case2", num_envs=16, seed=3, **conditions)
    resolved = exorl.resolve_config("case2", **conditions)
    r = collect(env, lambda obs: np.zeros((obs.shape[0], 8), np.float32), 3, env.episode_steps, 30.0, progress=False)
    env.close()
    after = push_recovery(r, resolved["perturbation"])
    t = np.array(after["time_s"])
    assert np.allclose(t, np.arange(1, 16) / 30.0)
    force, both = np.array(after["force_N"]), np.add(after["left"], after["right"])
    assert force[0] > 30.0 and (force[t >= 0.2] < 0.5).all(), force
    assert both[t <= 0.2].min() < both[-1] - 0.3, both
    assert push_recovery(r, resolved["perturbation"] | {"scale": 0.0}) is None
    assert push_recovery(r, resolved["perturbation"] | {"pulse_s": 0.5}) is None


@pytest.mark.parametrize("contact", ["compliant", "rigid"])
def test_the_ground_forces_balance_the_inversion_torque_about_its_axis(contact: str) -> None:
    # Standing still under constant inversion torques, each foot is in equilibrium about its
    # inversion axis (x; the sole lies 5 cm below it: sensor spheres 4 cm down, 1 cm radius): the
    # normal load's moment N c_lat, the lateral ground force's 0.05 F_y and the joint torque sum to
    # zero (the left axis is -x, the right +x; the foot's weight acts through the axis). The net
    # lateral ground force vanishes, so F_y is the squeeze pair, which carries part of the torque.
    from exorl.statistics import foot_squeeze

    env = exorl.make_vec("case1", num_envs=3, seed=0, motion="stand", randomization="none", rsi=False,
                         episode_cycles=1, action_mode="absolute", **{"contact.model": contact})
    env.reset(seed=0)
    a = np.zeros((3, 8), np.float32)
    a[0, [3, 7]] = 0.004
    a[1, [3, 7]] = -0.003
    a[2, 3] = 0.004
    for _ in range(45):
        info = env.step(a)[4]
    env.close()
    forces, cop, tau = info["sensor_forces"], info["cop"], info["torque"]
    normal, lateral = forces[..., 2].sum(-1), forces[..., 1].sum(-1)  # (envs, feet)
    tau_x = np.stack([-tau[:, 3], tau[:, 7]], axis=1)
    assert (np.abs(tau_x[:, 0]) > 1.5).all(), tau  # on the pads the foot rolls part of the way
    residual = normal * cop[..., 0] + 0.05 * lateral + tau_x
    assert np.abs(residual).max() < 0.1, residual
    assert np.abs(lateral.sum(1)).max() < 1.0, lateral
    assert np.allclose(foot_squeeze(forces), -lateral[:, 0], atol=0.5)
