//! A fixed scenario whose metrics must come out the same natively and in
//! the browser: the cross-platform determinism check.

use fmaac_core::policy_file::PolicyFile;
use fmaac_core::sensors::Scale;
use fmaac_core::{ActMode, Env, EnvConfig, EnvRng, HeuristicPolicy, NeuralPolicy, Policy};

/// A small fusion policy for 2 UAVs, one of the core crate's golden files.
pub const GOLDEN_FUSION: &[u8] = include_bytes!("../../core/tests/data/golden-fusion-v1.safetensors");

/// Bit patterns of an episode's outcome: score, small, big, collisions,
/// movement (f64 bits), and the per-UAV returns (f64 bits).
pub fn fingerprint(env: &Env) -> Vec<u64> {
    let m = env.metrics();
    let mut v = vec![m.score().to_bits() as u64, m.small_delivered as u64, m.big_delivered as u64, m.collisions as u64];
    v.push(m.movement.to_bits());
    v.extend(m.returns.iter().map(|r| r.to_bits()));
    v
}

fn play(cfg: EnvConfig, policy: &mut dyn Policy, mode: ActMode, seed: u64, steps: u32) -> Result<Vec<u64>, String> {
    play_every(cfg, policy, mode, seed, steps, 1)
}

fn play_every(
    cfg: EnvConfig,
    policy: &mut dyn Policy,
    mode: ActMode,
    seed: u64,
    steps: u32,
    period: u32,
) -> Result<Vec<u64>, String> {
    let mut env = Env::new(cfg).map_err(|e| e.to_string())?;
    env.reset(seed);
    fmaac_core::policy::play(&mut env, policy, mode, &mut EnvRng::new(seed), steps, period)
        .map_err(|e| e.to_string())?;
    Ok(fingerprint(&env))
}

/// Every scenario's fingerprint, by name: what `tests/fingerprints.json`
/// pins for both builds.
pub fn all() -> Result<serde_json::Value, String> {
    Ok(serde_json::json!({
        "planner_1000": planner_1000()?,
        "neural_1000": neural_1000()?,
        "neural_held_1000": neural_held_1000()?,
        "planner_observation_200": planner_observation_200()?,
    }))
}

/// 1000 steps of the scripted planner on the default config, seed 7.
pub fn planner_1000() -> Result<Vec<u64>, String> {
    let cfg = EnvConfig { episode_len: 1000, ..EnvConfig::default() };
    play(cfg.clone(), &mut HeuristicPolicy::new(Scale::for_config(&cfg)), ActMode::Greedy, 7, 1000)
}

/// 1000 steps of the golden fusion actors driving 6 UAVs (round-robin),
/// sampling from their probabilities, so every probability bit counts.
pub fn neural_1000() -> Result<Vec<u64>, String> {
    let file = PolicyFile::from_bytes(GOLDEN_FUSION).map_err(|e| e.to_string())?;
    let cfg = file.adapt_env(EnvConfig { num_agents: 6, episode_len: 1000, ..EnvConfig::default() });
    play(cfg, &mut NeuralPolicy::new(file.actors), ActMode::Sample, 11, 1000)
}

/// The same actors deciding every 5 steps and holding their actions in
/// between (a decision period, as a file trained with k = 5 plays).
pub fn neural_held_1000() -> Result<Vec<u64>, String> {
    let file = PolicyFile::from_bytes(GOLDEN_FUSION).map_err(|e| e.to_string())?;
    let cfg = file.adapt_env(EnvConfig { num_agents: 6, episode_len: 1000, ..EnvConfig::default() });
    play_every(cfg, &mut NeuralPolicy::new(file.actors), ActMode::Sample, 11, 1000, 5)
}

/// The page's default world (its form's values), as JSON.
pub const PAGE_WORLD: &str =
    r#"{"num_agents":5,"num_buildings":3,"map_size":13,"max_small":100,"max_big":100,"episode_len":3000}"#;

/// UAV 1's observation (f32 bits) after 200 steps of the planner in the
/// playground on the page's default world, seed 3: what the page's sensor
/// view must show for `#seed=3&policy=planner` after 200 steps.
pub fn planner_observation_200() -> Result<Vec<u64>, String> {
    let mut pg = crate::Playground::try_new(PAGE_WORLD, 3).map_err(|e| e.to_string())?;
    pg.try_set_policy("planner").map_err(|e| e.to_string())?;
    pg.step(200);
    Ok(pg.observation(1).iter().map(|v| v.to_bits() as u64).collect())
}
