"""sim.task_env: the Gymnasium environment of any task given by its parts (here phototaxis-obstacles)."""

import numpy as np
import pytest

from logs.errors import ParameterError
from sim.env import PHOTOTAXIS_OBSTACLES_ID
from sim.network import random_network
from sim.task_env import TaskEnv
from sim.tasks import get_task
from sim.tasks.phototaxis_obstacles import LightProxCoupling, phototaxis_avoider
from sim.trials import TrialSpec
from sim.world import WorldConfig

BASE = get_task("phototaxis-obstacles")
TASK = BASE.replace(trials=BASE.trials.replace(steps=120))


@pytest.mark.parametrize("which", ["avoider", "random, roles moved, actuator noise", "the paper's task, both noises"])
def test_task_env_driven_by_a_network_is_the_reference_step_by_step(which):
    from sim.tasks.runner import run_reference

    if which == "avoider":
        net, task = phototaxis_avoider(), TASK
    elif which.startswith("random"):
        c = LightProxCoupling(nodes=((11, 2, 7, 0), (5, 9), (3,), (12,)))
        net, task = random_network(14, 3, rng=9), TASK.replace(coupling=c, world=WorldConfig(actuator_noise=0.2))
    else:
        paper = get_task("clap-light")
        net = random_network(20, 3, rng=9)
        task = paper.replace(world=WorldConfig(sensor_noise=0.3, actuator_noise=0.2),
                             trials=paper.trials.replace(steps=120, clap_range=(40, 80)))
    cp = task.coupling
    specs = task.make_trials(3, net.n, 4)
    want = run_reference(task, net, specs)  # (the parts' readable runner)
    env = TaskEnv(task=task, n_nodes=net.n)
    for j, spec in enumerate(specs):
        obs, info = env.reset(options={"trial": spec})
        assert info["trial"] is spec and obs in env.observation_space
        state = np.array(spec.state0, dtype=bool)
        for t in range(task.trials.steps):
            assert env.pose == tuple(want.pose[j, t])
            assert obs["inputs"].tolist() == want.sensors[j, t].tolist() and obs["step"] == t + 1
            state = net.step(state, dict(zip(cp.input_nodes, (int(b) for b in obs["inputs"]))))
            obs, reward, terminated, truncated, info = env.step([int(state[k]) for k in cp.output_nodes])
            assert reward == want.score[j, t] and terminated == (t + 1 == task.trials.steps) and truncated is False
            assert info["values"].tolist() == ([] if want.values is None else want.values[j, t].tolist())
        assert env.pose == tuple(want.final_pose[j]) == info["pose"] and obs["step"] == task.trials.steps + 1
    assert 0 < want.score.sum() < want.score.size and want.sensors[..., 4:].any()  # scored and unscored steps, the box seen


def test_task_env_defaults_checker_make_and_bad_input():
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    env = TaskEnv()
    assert env.task == BASE and env.observation_space["inputs"].n == 6 and env.action_space.n == 2
    assert env.observation_space["step"].n == 1001
    check_env(env, skip_render_check=True)
    made = gymnasium.make("sim.env:" + PHOTOTAXIS_OBSTACLES_ID)
    assert made.spec.id == PHOTOTAXIS_OBSTACLES_ID and isinstance(made.unwrapped, TaskEnv) and made.unwrapped.task == BASE
    obs, info = TaskEnv(task=TASK).reset(seed=5)
    assert info["trial"] == TASK.make_trials(1, 20, 5)[0]
    # light ahead on the diagonal, nothing near: the light bits are sector 1's Gray code 0001, no proximity bit
    env = TaskEnv(task=TASK)
    obs, _ = env.reset(options={"trial": TrialSpec(x=0.15, y=0.15, heading=np.pi / 4, state0=(0,) * 20)})
    assert obs["inputs"].tolist() == [0, 0, 0, 1, 0, 0]
    assert env.step([1, 1])[1] == 1.0 and env.step([0, 0])[1] == 0.0  # nearer the light; standing still
    with pytest.raises(ParameterError, match=r"must be the wheel commands \(left, right\), each 0 or 1; got \[1, 2\]"):
        env.step([1, 2])
    with pytest.raises(ParameterError, match=r"The 'task' parameter must be a task given by its parts \(a ComposedTask\) "
                                             r"or its name; got WorldConfig\."):
        TaskEnv(task=WorldConfig())
    with pytest.raises(ParameterError, match="The 'task' parameter must be one of"):
        TaskEnv(task="maze")
