//! A module's float parameters as plain data, and back: what a checkpoint
//! stores. Parameter ids are kept, because the optimiser's state is keyed
//! by them.

use anyhow::{Result, bail};
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::tensor::{Tensor, TensorData};

/// One parameter tensor.
#[derive(Clone, Debug, PartialEq)]
pub struct SavedParam {
    /// burn's parameter id.
    pub id: u64,
    /// Dimensions.
    pub shape: Vec<usize>,
    /// Values, row-major.
    pub data: Vec<f32>,
}

/// Every float parameter of `module`, in visiting order.
pub fn save<M: Module>(module: &M) -> Vec<SavedParam> {
    struct Save(Vec<SavedParam>);
    impl ModuleVisitor for Save {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let t = param.val().inner();
            let shape = t.dims().to_vec();
            let data = t.into_data().try_to_vec::<f32>().unwrap_or_default();
            self.0.push(SavedParam { id: param.id.val(), shape, data });
        }
    }
    let mut s = Save(Vec::new());
    module.visit(&mut s);
    s.0
}

/// `module` with its parameters (values and ids) replaced by `saved`,
/// which must match it in count and shapes.
pub fn load<M: Module>(module: M, saved: &[SavedParam]) -> Result<M> {
    struct Load<'a> {
        saved: std::slice::Iter<'a, SavedParam>,
        error: Option<String>,
        index: usize,
    }
    impl ModuleMapper for Load<'_> {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let index = self.index;
            self.index += 1;
            let Some(s) = self.saved.next() else {
                self.error.get_or_insert_with(|| format!("parameter {index} is missing"));
                return param;
            };
            let (_, current, mapper) = param.consume();
            if current.dims()[..] != s.shape[..] || s.data.len() != s.shape.iter().product::<usize>() {
                self.error.get_or_insert_with(|| {
                    format!("parameter {index} has shape {:?}, the network needs {:?}", s.shape, current.dims())
                });
                return Param::from_mapped_value(ParamId::new(), current, mapper);
            }
            let grad = current.is_require_grad();
            let value = Tensor::<D>::from_data(TensorData::new(s.data.clone(), s.shape.clone()), &current.device());
            Param::from_mapped_value(ParamId::from(s.id), value.set_require_grad(grad), mapper)
        }
    }
    let mut l = Load { saved: saved.iter(), error: None, index: 0 };
    let module = module.map(&mut l);
    if let Some(e) = l.error {
        bail!(e);
    }
    if l.saved.next().is_some() {
        bail!("{} parameters saved, the network has {}", saved.len(), l.index);
    }
    Ok(module)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::LinearConfig;
    use burn::tensor::Device;

    #[test]
    fn a_saved_module_loads_with_its_values_and_ids() {
        let device = Device::flex().autodiff();
        device.seed(1);
        let a = LinearConfig::new(3, 2).init(&device);
        let b = LinearConfig::new(3, 2).init(&device);
        let saved = save(&a);
        let loaded = load(b, &saved).unwrap();
        assert_eq!(save(&loaded), saved);
        assert_eq!(loaded.weight.id, a.weight.id);
        assert!(loaded.weight.val().is_require_grad());
        let wrong = LinearConfig::new(2, 2).init(&device);
        let err = load(wrong, &saved).unwrap_err().to_string();
        assert!(err.contains("shape [3, 2]"), "{err}");
        let err = load(LinearConfig::new(3, 2).with_bias(false).init(&device), &saved).unwrap_err().to_string();
        assert!(err.contains("2 parameters saved, the network has 1"), "{err}");
    }
}
