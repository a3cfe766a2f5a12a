"""Renamed arguments, fields and config keys: the former name still works, with a FutureWarning, gives the same
value as the new name, and giving both names is an error that names them."""

import dataclasses
import pickle

import numpy as np
import pytest

from acpp_drake import arms, config, studies
from acpp_drake.controllers import PDController
from acpp_drake.diagrams import build_joint_space_loop
from acpp_drake.studies.executor import run_key

RUN = dict(name="pd", controller="pd", q0=(0.0,) * 7, q_d=(0.1,) * 7, duration=0.1, period=0.01, kp=50.0, kv=10.0)
TASK = dict(
    name="t",
    kind="khatib",
    model="planar3",
    frame="planar3_tip",
    task_rows=(0, 1),
    q0=(0.3, 0.6, 0.9),
    duration=0.1,
    period=0.01,
    center=(1.0, 1.0),
    radius=0.1,
    angular_frequency=1.0,
    options=(("kz", 10.0), ("knu", 5.0)),
)


def test_a_joint_space_run_takes_the_former_name_of_the_true_reflected_inertia_scale():
    with pytest.warns(
        FutureWarning, match="reflected_inertia_scale is deprecated; it is now true_reflected_inertia_scale"
    ):
        old = studies.JointSpaceRun(**RUN, reflected_inertia_scale=0.5)
    new = studies.JointSpaceRun(**RUN, true_reflected_inertia_scale=0.5)
    assert old == new and old.true_reflected_inertia_scale == 0.5 and run_key(old) == run_key(new)
    assert pickle.loads(pickle.dumps(old)) == new  # a spec travels to worker processes
    assert dataclasses.replace(new, duration=0.2).true_reflected_inertia_scale == 0.5
    with pytest.raises(ValueError, match="^reflected_inertia_scale: the former name of true_reflected_inertia_scale"):
        studies.JointSpaceRun(**RUN, reflected_inertia_scale=0.5, true_reflected_inertia_scale=0.25)


def test_a_task_space_run_names_its_model_factors_and_takes_effects():
    with pytest.warns(FutureWarning, match="mass_scale is deprecated; it is now model_mass_scale"):
        old = studies.TaskSpaceRun(**TASK, mass_scale=0.5, inertia_scale=0.7)
    assert (old.model_mass_scale, old.model_inertia_scale) == (0.5, 0.7)
    assert old == studies.TaskSpaceRun(**TASK, model_mass_scale=0.5, model_inertia_scale=0.7)
    assert studies.TaskSpaceRun(**TASK).effects == arms.PlantEffects(effort_limits=True)
    with pytest.warns(FutureWarning, match="effort_limits is deprecated"):
        perfect = studies.TaskSpaceRun(**TASK, effort_limits=False)
    assert perfect.effects is None and perfect == studies.TaskSpaceRun(**TASK, effects=None)
    plant = perfect.make_controller().control_plant
    scaled = studies.TaskSpaceRun(**TASK, model_mass_scale=0.5).make_controller().control_plant
    masses = [
        [p.get_body(i).default_mass() for i in p.GetBodyIndices(p.GetModelInstanceByName("planar3"))]
        for p in (plant, scaled)
    ]
    np.testing.assert_allclose(masses[1], 0.5 * np.array(masses[0]), rtol=1e-12)  # the control plant's, as named


def test_the_loop_builder_takes_the_former_name_and_builds_the_same_true_plant():
    def reflected(**options):
        controller = PDController(arms.make_control_plant("lbr4p"), kp=50.0, kv=10.0, period=0.01)
        loop = build_joint_space_loop(controller, np.zeros(7), monitor_plant=False, **options)
        return [
            loop.plant.get_joint_actuator(i).default_reflected_inertia() for i in loop.plant.GetJointActuatorIndices()
        ]

    with pytest.warns(FutureWarning, match="it is now true_reflected_inertia_scale"):
        old = reflected(reflected_inertia_scale=0.5)
    np.testing.assert_allclose(old, reflected(true_reflected_inertia_scale=0.5), rtol=0)
    np.testing.assert_allclose(old, 0.5 * np.array(reflected()), rtol=1e-12)


def test_a_config_file_with_a_former_key_loads_with_a_warning(tmp_path):
    from pydrake.common.yaml import yaml_load

    @dataclasses.dataclass
    class Schema:
        true_reflected_inertia_scale: float = 1.0

    path = tmp_path / "old.yaml"
    path.write_text("reflected_inertia_scale: 0.25\n")
    with pytest.warns(FutureWarning, match="config key 'reflected_inertia_scale' is deprecated"):
        assert config.load_config(Schema, path).true_reflected_inertia_scale == 0.25
    path.write_text("reflected_inertia_scale: 0.25\ntrue_reflected_inertia_scale: 0.5\n")
    with pytest.raises(ValueError, match="former name of 'true_reflected_inertia_scale'"):
        config.load_config(Schema, path)
    assert yaml_load(filename=str(path))["true_reflected_inertia_scale"] == 0.5
