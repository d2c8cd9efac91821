"""Bad input at every public entry point gives an ``exorl.ExorlError`` (never a Rust panic, a
crash or a silent acceptance): NaN and inf, wrong shapes, dtypes and memory layouts, negative, zero
and huge sizes, unknown keys, wrong types, malformed URDFs, motion tables and checkpoints."""

import gymnasium as gym
import numpy as np
import pytest
import torch

import exorl
from exorl import _core
from exorl.cli import main
from exorl.policy_io import EvaluationError
from exorl.ppo.checkpoint import CheckpointError, load_checkpoint, load_policy

URDF = exorl.model_info("case1")["urdf"]

#: (dotted key, value) pairs that a preset must refuse, each named in the error.
BAD_OVERRIDES = [
    ("perturbation.hip_max", -1), ("perturbation.limb_max", -1), ("perturbation.scale", 1e308),
    ("perturbation.scale", -0.5), ("perturbation.hip_cone_deg", 181), ("perturbation.resample_s", 0),
    ("pd.torque_scale", -1), ("pd.torque_scale", 0), ("pd.kp", -900), ("pd.kv", float("nan")),
    ("pd.kp", float("inf")), ("sim.friction", -1), ("sim.physics_hz", 0), ("sim.control_hz", -30),
    ("sim.solver_iterations", 0), ("sim.solver_iterations", 10**9), ("contact.normal_stiffness", 0),
    ("contact.shear_damping", -1), ("human.k_strap", -2000), ("human.strap_radius", float("-inf")),
    ("reward.sigma_p", -2), ("reward.w_cop", float("nan")), ("stable_region.lateral", 0),
    ("stable_region.forward", -0.1), ("episode.max_height_error", 0), ("episode.max_tilt_deg", 360),
    ("episode.foot_lift", -0.03), ("episode.foot_slide", 0), ("episode.cycles", 2**62),
    ("episode.cycles", 0), ("episode.cycles", -3), ("episode.cycles", 2.5), ("episode.rsi_fraction", 2),
    ("randomization.train.latency", [0.0, 0.27]), ("randomization.test.mass", [1.5, 0.7]),
    ("randomization.test.friction", [-1.0, 1.0]), ("randomization.train.com", [0.9, float("inf")]),
    ("action.residual_range", [0.2, 0.2]), ("action.residual_range", [0.2, 0.2, 0.2, -0.1]),
    ("action.filter_cutoff_hz", 20), ("batch.num_threads", -1), ("batch.num_threads", 10**7),
    ("randomization.mode", "sometimes"), ("randomization.mode", 3), ("action.mode", True), ("episode.rsi", "yes"),
    ("perturbaton_scale", 1.0), ("reward.sigma_q", 1.0), ("model.urdf", 7), ("motion.name", ["squat"]),
    ("reward.sigma_p", np.float32(2.0)), ("reward", {"sigma_p": 2.0}),
]


def raises_exorl(fn, *args, match=None, kind=exorl.ExorlError, **kwargs):
    """Call ``fn``; assert it raises ``kind`` (an ExorlError subclass) whose message has ``match``."""
    with pytest.raises(BaseException) as info:
        fn(*args, **kwargs)
    assert isinstance(info.value, kind), f"{type(info.value).__mro__}: {info.value}"
    if match is not None:
        assert match in str(info.value), str(info.value)
    return info.value


def test_every_exorl_exception_derives_from_exorl_error():
    for cls in (exorl.ConfigError, exorl.UrdfError, exorl.SimulationError, exorl.ShapeError, exorl.WriteError,
                CheckpointError, EvaluationError):
        assert issubclass(cls, exorl.ExorlError), cls
    assert issubclass(exorl.ShapeError, ValueError) and exorl.ShapeError.__module__ == "exorl._core"
    assert issubclass(exorl.WriteError, OSError) and exorl.WriteError.__module__ == "exorl._core"


def test_the_mcap_writer_refuses_a_bad_path_or_episode_and_leaves_no_file(tmp_path):
    """``_core.write_mcap`` into a missing folder is a ``WriteError`` naming the file; a missing,
    mis-shaped, short or non-numeric episode array is a ``ShapeError`` naming it."""
    steps, links = 3, len(exorl.model_info("case1")["link_names"])
    episode = {f["name"]: np.zeros((steps, *f["shape"]), np.float32) for f in _core.info_table("case1")}
    episode |= {"action": np.zeros((steps, 8), np.float32), "reward": np.zeros(steps, np.float32),
                "link_poses": np.zeros((steps, links, 7))}
    _core.write_mcap(tmp_path / "ok.mcap", "case1", "{}", episode, {})
    raises_exorl(_core.write_mcap, tmp_path / "no" / "such.mcap", "case1", "{}", episode, {},
                 kind=exorl.WriteError, match="such.mcap")
    missing = {k: v for k, v in episode.items() if k != "com"}
    bad = [("cop", np.zeros((steps, 2, 3))), ("link_poses", np.zeros((steps - 1, links, 7))),
           ("torque", np.full((steps, 8), "a")), ("reward", None)]
    for name, value in bad:
        raises_exorl(_core.write_mcap, tmp_path / "bad.mcap", "case1", "{}", episode | {name: value}, {},
                     kind=exorl.ShapeError, match=name)
    raises_exorl(_core.write_mcap, tmp_path / "bad.mcap", "case1", "{}", missing, {}, kind=exorl.ShapeError, match="com")
    assert [p.name for p in tmp_path.iterdir()] == ["ok.mcap"]


@pytest.mark.parametrize("key,value", BAD_OVERRIDES, ids=[f"{k}={v!r}"[:40] for k, v in BAD_OVERRIDES])
def test_bad_overrides_are_config_errors_naming_the_key(key, value):
    e = raises_exorl(exorl.resolve_config, "case1", kind=exorl.ConfigError, **{key: value})
    assert key in str(e), str(e)
    assert "column" not in str(e), str(e)  # a NaN is not reported as a JSON parse error


def test_the_other_entry_points_refuse_overrides_alike():
    for entry in (exorl.make_vec, exorl.model_info, exorl.SquatEnv):
        raises_exorl(entry, "case1", match="perturbation.hip_max", **{"perturbation.hip_max": -1.0})
    raises_exorl(gym.make, "exorl/Squat-v0", config="case1", match="pd.kv", **{"pd.kv": float("nan")})
    raises_exorl(gym.make_vec, "exorl/Squat-v0", num_envs=2, config="case1", match="episode.cycles",
                 episode_cycles=2**62)
    raises_exorl(_core.BatchEnv, "case1", 1, 0, '{"pd.kp": NaN}', kind=exorl.ConfigError)
    raises_exorl(_core.BatchEnv, "case1", 1, 0, "[1, 2]", kind=exorl.ConfigError)
    raises_exorl(_core.resolve_config, "case1", '{"pd": 3}', kind=exorl.ConfigError, match="pd")
    raises_exorl(exorl.make_vec, "case9", kind=exorl.ConfigError, match="case1")


@pytest.mark.parametrize("num_envs", [0, -1, 10**6, 2**64, 2.5, "4", None])
def test_bad_sizes_are_config_errors(num_envs):
    raises_exorl(exorl.make_vec, "case1", num_envs=num_envs, kind=exorl.ConfigError, match="num_envs")


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5])
def test_bad_seeds_are_config_errors(seed):
    raises_exorl(exorl.make_vec, "case1", num_envs=1, seed=seed, kind=exorl.ConfigError, match="seed")
    env = exorl.make_vec("case1", num_envs=1)
    raises_exorl(env.reset, seed=seed, kind=exorl.ConfigError, match="seed")
    single = exorl.SquatEnv("case1")
    raises_exorl(single.reset, seed=seed, kind=exorl.ConfigError, match="seed")


@pytest.fixture(scope="module")
def vec():
    env = exorl.make_vec("case1", num_envs=2, seed=0, copy=False, action_mode="residual")
    env.reset(seed=0)
    yield env
    env.close()


BAD_ACTIONS = {
    "nan": np.full((2, 8), np.nan, np.float32), "inf": np.full((2, 8), -np.inf, np.float32),
    "one nan": np.where(np.arange(16).reshape(2, 8) == 11, np.nan, 0).astype(np.float32),
    "rows": np.zeros((3, 8), np.float32), "cols": np.zeros((2, 7), np.float32), "1-d": np.zeros(16, np.float32),
    "3-d": np.zeros((2, 8, 1), np.float32), "empty": np.zeros((0, 8), np.float32), "scalar": 0.0,
    "complex": np.zeros((2, 8), np.complex64), "strings": np.full((2, 8), "a"), "objects": np.full((2, 8), None),
    "bools": np.zeros((2, 8), bool), "ragged": [[0.0] * 8, [0.0] * 7], "none": None,
}


@pytest.mark.parametrize("name", BAD_ACTIONS)
def test_bad_actions_are_shape_errors(vec, name):
    raises_exorl(vec.step, BAD_ACTIONS[name], kind=exorl.ShapeError, match="action")


@pytest.mark.parametrize("name", [*BAD_ACTIONS, "float64", "int32", "big-endian", "list"])
def test_the_native_step_refuses_bad_actions(vec, name):
    bad = {"float64": np.zeros((2, 8)), "int32": np.zeros((2, 8), np.int32),
           "big-endian": np.zeros((2, 8), ">f4"), "list": [[0.0] * 8] * 2}.get(name, BAD_ACTIONS.get(name))
    raises_exorl(vec._core.step, bad, kind=exorl.ShapeError, match="action")


def test_actions_are_read_in_index_order_whatever_their_layout():
    rng = np.random.default_rng(0)
    a = rng.uniform(-1, 1, (2, 8)).astype(np.float32)
    wide = np.zeros((2, 16), np.float32)
    wide[:, ::2] = a
    layouts = {"c": a, "fortran": np.asfortranarray(a), "strided": wide[:, ::2], "reversed": a[::-1].copy()[::-1]}
    results = {}
    for name, actions in layouts.items():
        env = _core.BatchEnv("case1", 2, 0, '{"action_mode": "residual", "rsi": false}')
        for _ in range(3):
            env.step(actions)
        results[name] = env.obs.copy()
        env.close()
    assert layouts["fortran"].flags.f_contiguous and not layouts["strided"].flags.contiguous
    for name, obs in results.items():
        np.testing.assert_array_equal(obs, results["c"], err_msg=name)


def test_actions_may_be_a_view_of_the_envs_own_arrays(vec):
    _, _, _, _, info = vec.step(np.zeros((2, 8), np.float32))  # copy=False: the native buffers
    before = info["joint_pos"].copy()
    vec._core.step(vec._core.info["torque"][:, :8])  # rewritten by the very step it drives
    obs, _, _, _, _ = vec.step(info["joint_pos"])
    assert np.isfinite(obs).all() and not np.array_equal(info["joint_pos"], before)


def test_a_closed_env_and_bad_indices(vec):
    raises_exorl(vec._core.link_poses, 99, kind=exorl.ShapeError, match="99")
    raises_exorl(vec._core.link_poses, -1, kind=exorl.ShapeError, match="-1")
    env = exorl.make_vec("case1", num_envs=1)
    env.close()
    raises_exorl(env._core.step, np.zeros((1, 8), np.float32), kind=exorl.SimulationError, match="closed")
    raises_exorl(env._core.reset, kind=exorl.SimulationError, match="closed")


def urdf_edits():
    thigh = URDF.index('<link name="thigh_l">')
    def at_thigh(old, new):
        return URDF[:thigh] + URDF[thigh:].replace(old, new, 1)
    return {
        "nan mass": (at_thigh('mass value="2.6"', 'mass value="nan"'), "thigh_l"),
        "inf mass": (at_thigh('mass value="2.6"', 'mass value="inf"'), "thigh_l"),
        "negative mass": (at_thigh('mass value="2.6"', 'mass value="-2.6"'), "thigh_l"),
        "nan inertia": (at_thigh('ixx="0.0398"', 'ixx="NaN"'), "thigh_l"),
        "negative inertia": (at_thigh('ixx="0.0398"', 'ixx="-1"'), "thigh_l"),
        "inf origin": (at_thigh('<origin xyz="0 0 -0.18"/>', '<origin xyz="0 0 inf"/>'), "thigh_l"),
        "nan limit": (URDF.replace('upper="2.10"', 'upper="nan"', 1), "hip_"),
        "negative effort": (URDF.replace('effort="100"', 'effort="-100"', 1), "effort"),
        "renamed thigh": (URDF.replace('"thigh_r"', '"femur_r"'), "thigh_r"),
        "renamed shank": (URDF.replace('"shank_l"', '"tibia_l"'), "shank_l"),
        "missing joint": (URDF.replace('name="knee_r"', 'name="knee_x"'), "knee_r"),
        "malformed": ("<robot name='x'><link name=", "malformed"),
        "empty": ("", "malformed"),
        "binary": ("\x00\x01\x02", "malformed"),
    }


@pytest.mark.parametrize("name", list(urdf_edits()))
def test_broken_urdf_files_are_urdf_errors(tmp_path, name):
    text, says = urdf_edits()[name]
    path = tmp_path / "exo.urdf"
    path.write_text(text)
    for entry in (exorl.model_info, exorl.make_vec):
        e = raises_exorl(entry, "case1", kind=exorl.UrdfError, **{"model.urdf": str(path)})
        assert says in str(e) and str(path) in str(e), str(e)
    human = raises_exorl(exorl.model_info, "case3", kind=exorl.UrdfError, **{"human.urdf": str(path)})
    assert str(path) in str(human)


def test_missing_files_are_exorl_errors(tmp_path):
    e = raises_exorl(exorl.make_vec, "case1", kind=exorl.UrdfError, **{"model.urdf": str(tmp_path / "no.urdf")})
    assert isinstance(e.__cause__, FileNotFoundError)
    raises_exorl(exorl.make_vec, "case1", kind=exorl.ConfigError, match="no.toml", motion=str(tmp_path / "no.toml"))


MOTIONS = {
    "inf period": "name='x'\nperiod=inf\nkeyframes=[[0.0,0,0,0,0]]",
    "huge period": "name='x'\nperiod=1e12\nkeyframes=[[0.0,0,0,0,0]]",
    "nan period": "name='x'\nperiod=nan\nkeyframes=[[0.0,0,0,0,0]]",
    "zero period": "name='x'\nperiod=0.0\nkeyframes=[[0.0,0,0,0,0]]",
    "nan keyframe": "name='x'\nperiod=1.0\nkeyframes=[[0.0,0,0,0,0],[0.5,0,nan,0,0]]",
    "inf keyframe": "name='x'\nperiod=1.0\nkeyframes=[[0.0,0,0,inf,0]]",
    "extra column": "name='x'\nperiod=1.0\nkeyframes=[[0.0,0,0,0,0,0.3]]",
    "short row": "name='x'\nperiod=1.0\nkeyframes=[[0.0,0,0,0]]",
    "no keyframes": "name='x'\nperiod=1.0\nkeyframes=[]",
    "unordered": "name='x'\nperiod=1.0\nkeyframes=[[0.5,0,0,0,0],[0.2,0,0,0,0]]",
    "unknown key": "name='x'\nperiod=1.0\nkeyframes=[[0.0,0,0,0,0]]\nspeed=2",
    "wrong type": "name='x'\nperiod='slow'\nkeyframes=[[0.0,0,0,0,0]]",
    "not toml": "period = = 1",
}


@pytest.mark.parametrize("name", MOTIONS)
def test_broken_motion_tables_are_config_errors(tmp_path, name):
    path = tmp_path / "motion.toml"
    path.write_text(MOTIONS[name])
    raises_exorl(exorl.make_vec, "case1", num_envs=1, motion=str(path), kind=exorl.ConfigError, match="motion")


#: `exorl train` options of a tiny run.
TINY = ["--num-envs", "4", "--env", "episode_cycles=1", "--no-progress", "--ppo", "rollout_size=64",
        "minibatch_size=32", "num_epochs=1", "actor_hidden=[8]", "critic_hidden=[8]", "--env-threads", "1"]


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A real one-update run folder (its latest checkpoint model_000001.pt)."""
    out = tmp_path_factory.mktemp("run")
    assert main(["train", *TINY, "--total-steps", "64", "--out", str(out), "--save-every", "7"]) == 0
    return out


def corrupt_copies(path, folder):
    """Broken versions of checkpoint ``path`` in ``folder``: truncated, garbage, not a dict, keys missing."""
    data = path.read_bytes()
    files = {"truncated": data[: len(data) // 2], "garbage": b"not a checkpoint at all", "empty": b""}
    for name, content in files.items():
        (folder / f"{name}.pt").write_bytes(content)
    torch.save([1, 2, 3], folder / "list.pt")
    full = torch.load(path, weights_only=True)
    torch.save({k: v for k, v in full.items() if k != "obs_normalizer"}, folder / "no_normalizer.pt")
    torch.save(full | {"obs_dim": 3}, folder / "wrong_size.pt")
    return [folder / f"{n}.pt" for n in [*files, "list", "no_normalizer", "wrong_size"]]


def test_broken_checkpoints_are_checkpoint_errors_naming_the_file(checkpoint, tmp_path):
    for path in corrupt_copies(checkpoint / "model_000001.pt", tmp_path):
        e = raises_exorl(load_policy, path, 150, 8, kind=CheckpointError)
        assert str(path) in str(e), str(e)
    raises_exorl(load_checkpoint, tmp_path / "absent.pt", kind=CheckpointError, match="absent.pt")


def test_resume_falls_back_from_a_truncated_latest_checkpoint(checkpoint, tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    for f in checkpoint.iterdir():
        if f.is_file():
            (run / f.name).write_bytes(f.read_bytes())
    data = (run / "model_000001.pt").read_bytes()
    (run / "model_000002.pt").write_bytes(data[: len(data) // 3])
    capsys.readouterr()
    # no --save-every, --env-threads, --num-envs or --ppo: the run's config.toml has them
    assert main(["train", "--out", str(run), "--resume", "--total-steps", "128", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "model_000002.pt" in err and "trying the checkpoint before it" in err and "model_000001.pt" in err
    saved = (run / "config.toml").read_text()
    assert "save_every = 7" in saved and "env_threads = 1" in saved
    # every checkpoint broken: a one-line error naming the last one tried, exit code 2
    for f in run.glob("model_*.pt"):
        f.write_bytes(b"broken")
    assert main(["train", "--out", str(run), "--resume", "--total-steps", "256"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if line.startswith("exorl train: error:")]
    assert len(errors) == 1 and errors == err[-1:] and "model_000001.pt" in err[-1], err


@pytest.mark.parametrize("args,says", [
    (["--env", "perturbation.hip_max=-1"], "perturbation.hip_max"),
    (["--env", "pd.kp=NaN"], "pd.kp"),
    (["--env", "episode_cycles=4611686018427387904"], "episode.cycles"),
    (["--env", "no_such_key=1"], "no_such_key"),
    (["--num-envs", "0"], "num_envs"),
    (["--num-envs", "-4"], "num_envs"),
    (["--save-every", "0"], "save-every"),
    (["--torch-threads", "0"], "torch-threads"),
    (["--ppo", "learning_rate=NaN"], "learning_rate"),
    (["--ppo", "learning_rat=1"], "learning_rat"),
    (["--ppo", "rollout_size=-64"], "rollout_size"),
    (["--preset", "slow"], "slow"),
    (["--config", "case9"], "case9"),
    (["--init-from", "/no/such/model.pt"], "/no/such/model.pt"),
])
def test_the_train_command_reports_bad_options_in_one_line(tmp_path, capsys, args, says):
    assert main(["train", "--total-steps", "64", "--out", str(tmp_path / "r"), "--no-progress", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("exorl train: error:") and says in err[0], err


@pytest.mark.parametrize("args,says", [
    (["--controller", "pd-reference", "--envs", "0"], "envs"),
    (["--controller", "pd-reference", "--envs", "2", "--env", "pd.kv=inf"], "pd.kv"),
    (["--controller", "pd-reference", "--envs", "2", "--perturbation-scale", "1e308"], "perturbation.scale"),
    (["--controller", "pd-reference", "--envs", "2", "--randomization", "often"], "often"),
    (["--checkpoint", "/no/such/model.pt", "--envs", "2"], "/no/such/model.pt"),
])
def test_the_evaluate_command_reports_bad_options_in_one_line(tmp_path, capsys, args, says):
    assert main(["evaluate", "--out", str(tmp_path / "e"), "--no-progress", "--no-figures", "--no-mcap", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("exorl evaluate: error:") and says in err[0], err


def test_the_evaluate_command_refuses_a_corrupt_checkpoint(checkpoint, tmp_path, capsys):
    for path in corrupt_copies(checkpoint / "model_000001.pt", tmp_path)[:4]:
        assert main(["evaluate", "--checkpoint", str(path), "--envs", "2", "--out", str(tmp_path / "e"),
                     "--no-progress", "--no-figures", "--no-mcap"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(path) in err[0], err


def test_other_exceptions_surface_as_bugs(monkeypatch):
    import exorl.train

    def broken(opts):
        raise KeyError("a bug")
    monkeypatch.setattr(exorl.train, "run", broken)
    with pytest.raises(KeyError):
        main(["train"])
