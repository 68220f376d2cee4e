//! The MLP critics of MADDPG and DDPG (the PyTorch MADDPG port): one per
//! agent, `input -> hidden -> hidden -> 1`, ReLU, batched over agents.
//!
//! What a critic sees is the only difference between the two baselines:
//! DDPG's critic i sees its own observation and action, MADDPG's sees every
//! agent's (all observations, then all actions, in agent order, as the port
//! concatenates them). [`own_input`] and [`joint_input`] build those rows.

use burn::module::Module;
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

use super::agent_linear::AgentLinear;
use super::pair_matrix;

/// N critics `Q_i(input_i)`.
#[derive(Module, Debug)]
pub struct MlpCritic {
    fc1: AgentLinear,
    fc2: AgentLinear,
    out: AgentLinear,
}

impl MlpCritic {
    /// Fresh critics for `agents` agents with `inputs` inputs each.
    pub fn init(agents: usize, inputs: usize, hidden: usize, device: &Device) -> Self {
        Self {
            fc1: AgentLinear::init(agents, inputs, hidden, inputs, true, device),
            fc2: AgentLinear::init(agents, hidden, hidden, hidden, true, device),
            out: AgentLinear::init(agents, hidden, 1, hidden, true, device),
        }
    }

    /// Q values.
    ///
    /// # Shapes
    /// - `input`: `[agents, batch, inputs]`
    /// - output: `[agents, batch, 1]`
    pub fn forward(&self, input: Tensor<3>) -> Tensor<3> {
        self.out.forward(relu(self.fc2.forward(relu(self.fc1.forward(input)))))
    }
}

/// DDPG: critic i's row is its own observation and action.
///
/// # Shapes
/// - `obs`: `[agents, batch, obs_dim]`, `actions`: `[agents, batch, 7]`
/// - output: `[agents, batch, obs_dim + 7]`
pub fn own_input(obs: Tensor<3>, actions: Tensor<3>) -> Tensor<3> {
    Tensor::cat(vec![obs, actions], 2)
}

/// `[agents, batch, d]` agent-major rows as `[batch, agents * d]` joint
/// rows (agent 0's values first).
fn joint_rows(x: Tensor<3>) -> Tensor<2> {
    let [n, b, d] = x.dims();
    x.swap_dims(0, 1).reshape([b, n * d])
}

/// MADDPG: every critic's row is the joint observation and the joint
/// action, the same for all.
///
/// # Shapes
/// - `obs`: `[agents, batch, obs_dim]`, `actions`: `[agents, batch, 7]`
/// - output: `[agents, batch, agents * (obs_dim + 7)]`
pub fn joint_input(obs: Tensor<3>, actions: Tensor<3>) -> Tensor<3> {
    let n = obs.dims()[0];
    let joint = Tensor::cat(vec![joint_rows(obs), joint_rows(actions)], 1);
    joint.unsqueeze::<3>().repeat_dim(0, n)
}

/// MADDPG's actor update: critic i sees agent i's action `own_i` (which
/// carries the gradient) and every other agent j's `others_j`.
///
/// # Shapes
/// - `obs`: `[agents, batch, obs_dim]`; `own`, `others`: `[agents, batch, 7]`
/// - output: `[agents, batch, agents * (obs_dim + 7)]`
pub fn joint_input_with_own(obs: Tensor<3>, own: Tensor<3>, others: Tensor<3>) -> Tensor<3> {
    let [n, b, a] = own.dims();
    let device = own.device();
    // mix[i, j] = own_j where i = j, others_j elsewhere: [critic, slot, batch, 7].
    let is_self = pair_matrix(n, 1.0, 0.0, &device).reshape([n, n, 1, 1]);
    let not_self = pair_matrix(n, 0.0, 1.0, &device).reshape([n, n, 1, 1]);
    let mix = is_self * own.unsqueeze::<4>() + not_self * others.unsqueeze::<4>();
    let actions = mix.swap_dims(1, 2).reshape([n, b, n * a]);
    let obs = joint_rows(obs).unsqueeze::<3>().repeat_dim(0, n);
    Tensor::cat(vec![obs, actions], 2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::TensorData;

    fn t3(v: Vec<f32>, shape: [usize; 3]) -> Tensor<3> {
        Tensor::from_data(TensorData::new(v, shape), &Device::flex())
    }

    fn values(t: Tensor<3>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().unwrap()
    }

    // Two agents, one sample, 1-float observations and 2-wide "actions"
    // (the layout code does not care about the width).
    fn obs() -> Tensor<3> {
        t3(vec![10.0, 20.0], [2, 1, 1])
    }
    fn acts() -> Tensor<3> {
        t3(vec![1.0, 0.0, 0.0, 1.0], [2, 1, 2])
    }

    #[test]
    fn ddpg_critic_sees_only_its_own_observation_and_action() {
        assert_eq!(values(own_input(obs(), acts())), vec![10.0, 1.0, 0.0, 20.0, 0.0, 1.0]);
    }

    #[test]
    fn maddpg_critic_sees_all_observations_then_all_actions() {
        let row = vec![10.0, 20.0, 1.0, 0.0, 0.0, 1.0];
        assert_eq!(values(joint_input(obs(), acts())), [row.clone(), row].concat());
    }

    #[test]
    fn in_the_actor_update_each_critic_takes_only_its_own_agents_new_action() {
        let own = t3(vec![0.5, 0.5, 0.25, 0.75], [2, 1, 2]);
        let got = values(joint_input_with_own(obs(), own, acts()));
        // Critic 0: own action of agent 0, agent 1's other action; critic 1
        // the reverse.
        let critic0 = vec![10.0, 20.0, 0.5, 0.5, 0.0, 1.0];
        let critic1 = vec![10.0, 20.0, 1.0, 0.0, 0.25, 0.75];
        assert_eq!(got, [critic0, critic1].concat());
    }

    #[test]
    fn critics_are_independent_per_agent() {
        let device = Device::flex();
        let critic = MlpCritic::init(2, 3, 8, &device);
        let x = t3(vec![1.0, 2.0, 3.0, 1.0, 2.0, 3.0], [2, 1, 3]);
        let q = values(critic.forward(x));
        assert_eq!(q.len(), 2);
        assert_ne!(q[0], q[1], "two agents' critics are initialised apart");
    }
}
