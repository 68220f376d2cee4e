//! The subcommands of `trainer`, one module each: its arguments and its
//! run.

pub mod bench;
pub mod compare;
pub mod eval;
pub mod report;
pub mod runs;
pub mod train;

use anyhow::Result;
use fmaac_core::nn::ActorArch;

/// The burn device of a `--device` name.
pub fn device_of(name: &str) -> Result<burn::tensor::Device> {
    match name {
        "cpu" | "flex" => Ok(burn::tensor::Device::flex()),
        #[cfg(feature = "wgpu")]
        "wgpu" | "gpu" => Ok(burn::tensor::Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
        #[cfg(not(feature = "wgpu"))]
        "wgpu" | "gpu" => anyhow::bail!("this build has no GPU backend; build the trainer with `--features wgpu`"),
        other => anyhow::bail!("unknown --device {other:?}: `cpu` or `wgpu`"),
    }
}

/// Actor architectures, by name.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum ArchName {
    /// The F-MAAC sensor-fusion actor.
    Fusion,
    /// The MAAC MLP actor.
    Maac,
}

/// The architecture of a name, and the algorithm it belongs to.
pub fn arch_of(arch: ArchName) -> (ActorArch, &'static str) {
    match arch {
        ArchName::Fusion => (ActorArch::fusion(), "fmaac"),
        ArchName::Maac => (ActorArch::maac(), "maac"),
    }
}

/// The parser of `--algo` and its kin: the learners' names, which `--help`
/// lists.
pub fn algo() -> impl clap::builder::TypedValueParser<Value = fmaac_trainer::train::Algo> {
    use clap::builder::TypedValueParser;
    use fmaac_trainer::train::Algo;
    clap::builder::PossibleValuesParser::new(Algo::ALL.map(Algo::name)).try_map(|s| Algo::from_name(&s))
}
