"""`exorl bench --mujoco`: without MuJoCo it names the extra to install; with it, the MJCF model
built from the URDFs carries exorl's masses, actuators and time step."""

import sys

import pytest

import exorl
from exorl import bench


def test_without_mujoco_the_comparison_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` now fails as if absent
    with pytest.raises(exorl.ExorlError, match=r"pip install 'exorl\[mujoco\]'"):
        bench.run(bench.BenchOptions(configs=["case1"], num_envs=[1], threads=[1], mujoco=True))


@pytest.mark.parametrize("config", ["case1", "case3"])
def test_the_mujoco_model_has_exorls_masses_actuators_and_step(config):
    pytest.importorskip("mujoco")
    from exorl import bench_mujoco

    model = bench_mujoco.load(config)
    assert model.body_mass.sum() == pytest.approx(exorl.model_info(config)["total_mass"], abs=1e-9)
    assert [model.actuator(i).name for i in range(model.nu)] == list(exorl._core.JOINTS)
    assert model.opt.timestep == pytest.approx(1 / 900)
