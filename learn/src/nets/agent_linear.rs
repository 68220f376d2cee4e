//! Per-agent linear layers evaluated as one batched matmul.
//!
//! MAAC's critic has a separate encoder and Q head per agent. Holding the N
//! weight matrices as one `[N, in, out]` tensor turns N small products into
//! one batched product over agent-major activations `[N, batch, in]`, which
//! is what makes an update fast on a CPU.

use burn::module::{Module, Param};
use burn::tensor::{Device, Distribution, Tensor};

/// N independent `in -> out` linear layers, one per agent.
#[derive(Module, Debug)]
pub struct AgentLinear {
    /// `[agents, in, out]`.
    pub weight: Param<Tensor<3>>,
    /// `[agents, 1, out]`.
    pub bias: Option<Param<Tensor<3>>>,
}

impl AgentLinear {
    /// PyTorch's (and burn's) default initialisation: weights and biases
    /// uniform in `±1/sqrt(fan_in)`. `fan_in` is given separately where
    /// some inputs are structurally zero (see the critic's DV layer).
    pub fn init(agents: usize, inputs: usize, outputs: usize, fan_in: usize, bias: bool, device: &Device) -> Self {
        let k = 1.0 / (fan_in.max(1) as f64).sqrt();
        let uniform =
            |shape: [usize; 3]| Param::from_tensor(Tensor::random(shape, Distribution::Uniform(-k, k), device));
        Self { weight: uniform([agents, inputs, outputs]), bias: bias.then(|| uniform([agents, 1, outputs])) }
    }

    /// `x_i W_i + b_i` for every agent i. A layer of one agent is shared:
    /// it maps every agent's rows with the same `W`, `b` (parameter
    /// sharing), as one product over all agents' rows.
    ///
    /// # Shapes
    /// - `x`: `[agents, batch, in]`
    /// - output: `[agents, batch, out]`
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let [n, b, i] = x.dims();
        let shared = self.weight.dims()[0] == 1 && n > 1;
        let x = if shared { x.reshape([1, n * b, i]) } else { x };
        let y = x.matmul(self.weight.val());
        let y = match &self.bias {
            Some(bias) => y + bias.val(),
            None => y,
        };
        if shared {
            let out = y.dims()[2];
            y.reshape([n, b, out])
        } else {
            y
        }
    }

    /// How many agents have their own weights (1: shared by all).
    pub fn agents(&self) -> usize {
        self.weight.dims()[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::TensorData;

    #[test]
    fn each_agent_uses_its_own_weights() {
        let device = Device::flex();
        let mut l = AgentLinear::init(2, 2, 1, 2, true, &device);
        l.weight =
            Param::from_tensor(Tensor::from_data(TensorData::new(vec![1.0f32, 2.0, -1.0, 0.5], [2, 2, 1]), &device));
        l.bias = Some(Param::from_tensor(Tensor::from_data(TensorData::new(vec![0.5f32, -3.0], [2, 1, 1]), &device)));
        let x = Tensor::<3>::from_data(TensorData::new(vec![1.0f32, 1.0, 2.0, 4.0], [2, 1, 2]), &device);
        // Agent 0: 1 + 2 + 0.5; agent 1: -2 + 2 - 3.
        assert_eq!(l.forward(x).into_data().try_to_vec::<f32>().unwrap(), vec![3.5, -3.0]);
    }

    #[test]
    fn a_one_agent_layer_is_shared_by_every_agent() {
        let device = Device::flex();
        let mut l = AgentLinear::init(1, 2, 1, 2, true, &device);
        l.weight = Param::from_tensor(Tensor::from_data(TensorData::new(vec![1.0f32, 2.0], [1, 2, 1]), &device));
        l.bias = Some(Param::from_tensor(Tensor::from_data(TensorData::new(vec![0.5f32], [1, 1, 1]), &device)));
        // Three agents, two rows each.
        let x = Tensor::<3>::from_data(
            TensorData::new(vec![1.0f32, 1.0, 0.0, 1.0, 2.0, 0.0, 1.0, 0.0, -1.0, -1.0, 0.0, 0.0], [3, 2, 2]),
            &device,
        );
        let y = l.forward(x);
        assert_eq!(y.dims(), [3, 2, 1]);
        assert_eq!(y.into_data().try_to_vec::<f32>().unwrap(), vec![3.5, 2.5, 2.5, 1.5, -2.5, 0.5]);
        assert_eq!(l.agents(), 1);
    }
}
