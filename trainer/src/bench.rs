//! `trainer bench`: throughput measurements that docs/performance.md quotes.

use std::time::Instant;

use anyhow::Result;
use fmaac_core::{ActMode, Action, Env, EnvConfig, EnvRng, Policy, RandomPolicy};
use serde::Serialize;

/// Result of `trainer bench env`.
#[derive(Clone, Debug, Serialize)]
pub struct EnvBench {
    /// UAVs per environment.
    pub agents: usize,
    /// Steps measured (after warm-up).
    pub steps: u64,
    /// Wall time of the measured steps (s).
    pub seconds: f64,
    /// Environment steps per second, observations included.
    pub env_steps_per_sec: f64,
    /// UAV-steps per second (`env_steps_per_sec x agents`).
    pub uav_steps_per_sec: f64,
    /// Microseconds per environment step.
    pub micros_per_step: f64,
}

/// Steps one environment on the current thread with random actions,
/// resetting at each episode end, and times it.
pub fn env(cfg: &EnvConfig, steps: u64) -> Result<EnvBench> {
    let mut env = Env::new(cfg.clone())?;
    let n = cfg.num_agents;
    let layout = *env.layout();
    let mut rng = EnvRng::new(1);
    let mut policy = RandomPolicy;
    let mut actions = vec![Action::Hover; n];
    let mut probs = vec![0.0; n * Action::COUNT];
    let mut episode = 0;
    let mut run = |env: &mut Env, count: u64| -> Result<f64> {
        let mut checksum = 0.0f64;
        for _ in 0..count {
            if env.is_done() {
                episode += 1;
                env.reset(episode);
            }
            policy.act(env.observations(), &layout, ActMode::Sample, &mut rng, &mut probs, &mut actions)?;
            let s = env.step(&actions)?;
            checksum += s.rewards[0] as f64 + s.observations[s.observations.len() - 1] as f64;
        }
        Ok(checksum)
    };
    run(&mut env, (steps / 20).max(1000))?;
    let start = Instant::now();
    let checksum = run(&mut env, steps)?;
    let seconds = start.elapsed().as_secs_f64();
    std::hint::black_box(checksum);
    let per_sec = steps as f64 / seconds;
    Ok(EnvBench {
        agents: n,
        steps,
        seconds,
        env_steps_per_sec: per_sec,
        uav_steps_per_sec: per_sec * n as f64,
        micros_per_step: 1e6 / per_sec,
    })
}

/// Result of `trainer bench actor`.
#[derive(Clone, Debug, Serialize)]
pub struct ActorBench {
    /// `fusion` or `maac`.
    pub arch: String,
    /// Agents (one actor each) per forward pass.
    pub agents: usize,
    /// Multiply-adds of one actor's forward pass.
    pub macs_per_actor: usize,
    /// Forward passes timed.
    pub iterations: u64,
    /// Microseconds for all agents' action probabilities (the core kernel),
    /// median of the timed rounds.
    pub micros_per_forward: f64,
    /// Microseconds for the same with the textbook triple loop, measured in
    /// the same run.
    pub baseline_micros_per_forward: f64,
    /// `baseline / kernel`.
    pub speedup_vs_baseline: f64,
    /// Microseconds for the same actors on burn's flex backend (all agents in
    /// one batched call, softmax included), measured in the same run.
    pub burn_micros_per_forward: f64,
    /// `burn / kernel`.
    pub speedup_vs_burn: f64,
}

/// Textbook inference: each output a dot product down a weight column.
fn naive_logits(actor: &fmaac_core::nn::Actor, obs: &[f32], out: &mut [f32]) {
    use fmaac_core::nn::{Activation, ActorArch, Linear};
    fn dense(l: &Linear, x: &[f32], act: Option<Activation>) -> Vec<f32> {
        let mut y: Vec<f32> = (0..l.out_dim)
            .map(|o| (0..l.in_dim).fold(l.bias[o], |acc, i| acc + x[i] * l.weight[i * l.out_dim + o]))
            .collect();
        if let Some(a) = act {
            a.apply(&mut y);
        }
        y
    }
    let ls = actor.layers();
    let y = match actor.arch() {
        ActorArch::Mlp { activation, .. } => {
            let mut h = obs.to_vec();
            for l in &ls[..ls.len() - 1] {
                h = dense(l, &h, Some(*activation));
            }
            dense(&ls[ls.len() - 1], &h, None)
        }
        ActorArch::Fusion { activation, .. } => {
            let layout = actor.layout();
            let mut cat = dense(&ls[0], &obs[layout.raycast.range()], None);
            cat.extend(dense(&ls[1], &obs[layout.ins.range()], None));
            cat.extend(dense(&ls[2], &obs[layout.radar.range()], None));
            activation.apply(&mut cat);
            let h = dense(&ls[3], &cat, Some(*activation));
            dense(&ls[4], &h, None)
        }
    };
    out[..7].copy_from_slice(&y);
}

/// Times the action probabilities of `agents` actors of `arch` (untrained,
/// paper shapes) on observations from a real episode, against the textbook
/// loop and burn's flex backend in the same run.
pub fn actor(arch: fmaac_core::nn::ActorArch, name: &str, agents: usize, iterations: u64) -> Result<ActorBench> {
    use fmaac_core::NeuralPolicy;
    let cfg = EnvConfig { num_agents: agents, ..EnvConfig::default() };
    let mut env = Env::new(cfg)?;
    let layout = *env.layout();
    let mut rng = EnvRng::new(3);
    let device = burn::tensor::Device::flex();
    let nets =
        fmaac_learn::policy::random_nets(&arch, &EnvConfig { num_agents: agents, ..EnvConfig::default() }, 3, &device);
    let actors = nets.to_core()?;
    // A pool of real observations, so zero-skipping sees realistic inputs.
    let mut pool = Vec::new();
    let mut actions = vec![Action::Hover; agents];
    for t in 0..64 {
        for a in actions.iter_mut() {
            *a = Action::ALL[rng.below(7)];
        }
        env.step(&actions)?;
        if t % 4 == 0 {
            pool.push(env.observations().to_vec());
        }
    }
    let mut policy = NeuralPolicy::new(actors.clone());
    let mut probs = vec![0.0; agents * Action::COUNT];
    let mut sink = 0.0f32;
    // Rounds alternate kernel and baseline so both see the same machine
    // state; each reports its median round.
    const ROUNDS: u64 = 9;
    let per_round = (iterations / ROUNDS).max(1);
    let mut round = |f: &mut dyn FnMut(&[f32], &mut [f32])| {
        let start = Instant::now();
        for i in 0..per_round {
            let obs = &pool[i as usize % pool.len()];
            f(obs, &mut probs);
            sink += probs[0];
        }
        start.elapsed().as_secs_f64() * 1e6 / per_round as f64
    };
    let (mut kernel, mut baseline, mut on_burn) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        on_burn.push(round(&mut |obs, p| {
            // All agents in one call: [agents, 1, len] (softmax included).
            let x = burn::tensor::Tensor::<3>::from_data(
                burn::tensor::TensorData::new(obs.to_vec(), [agents, 1, layout.len()]),
                &device,
            );
            let probs = burn::tensor::activation::softmax(nets.forward(x), 2);
            if let Ok(v) = probs.into_data().try_to_vec::<f32>() {
                p.copy_from_slice(&v);
            }
        }));
        kernel.push(round(&mut |obs, p| {
            // The pool's rows are whole observations of this layout.
            let _ = policy.probabilities(obs, &layout, p);
        }));
        baseline.push(round(&mut |obs, p| {
            for (u, (row, out)) in obs.chunks_exact(layout.len()).zip(p.chunks_exact_mut(7)).enumerate() {
                naive_logits(&actors[u], row, out);
                fmaac_core::policy::softmax(out);
            }
        }));
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (kernel, baseline, on_burn) = (median(&mut kernel), median(&mut baseline), median(&mut on_burn));
    std::hint::black_box(sink);
    Ok(ActorBench {
        arch: name.into(),
        agents,
        macs_per_actor: arch.macs(&layout),
        iterations: per_round * ROUNDS,
        micros_per_forward: kernel,
        baseline_micros_per_forward: baseline,
        speedup_vs_baseline: baseline / kernel,
        burn_micros_per_forward: on_burn,
        speedup_vs_burn: on_burn / kernel,
    })
}

/// Result of `trainer bench update`.
#[derive(Clone, Debug, Serialize)]
pub struct UpdateBench {
    /// `maac` or `fmaac`.
    pub algo: String,
    /// Agents.
    pub agents: usize,
    /// Floats per observation.
    pub obs_dim: usize,
    /// Minibatch size.
    pub batch: usize,
    /// Updates timed (after warm-up).
    pub updates: usize,
    /// Median milliseconds per update (critic, all actors, targets).
    pub ms_per_update: f64,
    /// Fastest update (ms).
    pub min_ms: f64,
    /// Slowest update (ms).
    pub max_ms: f64,
    /// FLOPs of one update, counted from its layer shapes
    /// ([`crate::roofline`]; MAAC and F-MAAC only).
    pub flops_per_update: Option<f64>,
    /// `flops_per_update` over the median update time.
    pub gflops: Option<f64>,
    /// The best median rate of burn's matrix product on this machine over
    /// [`crate::roofline::GEMM_SIZES`], measured in the same run with the
    /// same threads.
    pub peak_gflops: f64,
    /// `gflops / peak_gflops`.
    pub fraction_of_peak: Option<f64>,
    /// Every size of the matrix-product micro-benchmark.
    pub gemm: Vec<crate::roofline::GemmRate>,
}

/// Times `updates` updates of the learner of `run` (its hyperparameters;
/// agents and observations from `cfg`), `batch` samples each, on
/// `device`; beside them, the matrix-product micro-benchmark of
/// [`crate::roofline`] in the same thread pool.
pub fn update(
    run: &crate::train::TrainConfig,
    cfg: &EnvConfig,
    batch: usize,
    updates: usize,
    device: &burn::tensor::Device,
) -> Result<UpdateBench> {
    // As training runs: denormals flushed.
    fmaac_learn::fpenv::with_flushed_denormals(|| {
        let buffer = fmaac_learn::replay::random_replay(cfg, 4 * batch, 7)?;
        let layout = fmaac_core::ObsLayout::new(cfg.resolved_radar_slots());
        let run = crate::train::TrainConfig { env: cfg.clone(), seed: 3, ..run.clone() };
        let algo = run.algo;
        let mut learner = crate::train::new_learner(&run, device)?;
        let mut rng = EnvRng::new(11);
        let mut b = fmaac_learn::replay::Batch::default();
        let mut times = Vec::with_capacity(updates);
        for k in 0..updates + 2 {
            buffer.sample(batch, true, &mut rng, &mut b);
            let start = Instant::now();
            std::hint::black_box(learner.update(&b, &mut rng));
            if k >= 2 {
                times.push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
        let s = fmaac_learn::stats::Summary::of(&times);
        let flops = match &run.hyper {
            crate::train::Hyper::Maac(h) => Some(crate::roofline::maac_update_flops(h, &layout, cfg.num_agents, batch)),
            _ => None,
        };
        let gflops = flops.map(|f| f / (s.median * 1e-3) / 1e9);
        let gemm = crate::roofline::gemm_rates(device, &crate::roofline::GEMM_SIZES, 1.0)?;
        let peak_gflops = gemm.iter().map(|g| g.gflops).fold(0.0, f64::max);
        Ok(UpdateBench {
            algo: algo.name().into(),
            agents: cfg.num_agents,
            obs_dim: layout.len(),
            batch,
            updates,
            ms_per_update: s.median,
            min_ms: s.min,
            max_ms: s.max,
            flops_per_update: flops,
            gflops,
            peak_gflops,
            fraction_of_peak: gflops.map(|g| g / peak_gflops.max(1e-9)),
            gemm,
        })
    })
}

/// One learner's figures in `trainer bench train`.
#[derive(Clone, Debug, Serialize)]
pub struct TrainRate {
    /// The learner.
    pub algo: String,
    /// Episodes trained.
    pub episodes: u64,
    /// Environment steps over all environments.
    pub env_steps: u64,
    /// Updates made (PPO: gradient steps).
    pub updates: u64,
    /// Wall time of the run (s).
    pub seconds: f64,
    /// End to end: environment steps per second, rollouts and updates.
    pub env_steps_per_sec: f64,
    /// The rollout phase alone: environment steps per second of the time
    /// spent choosing actions and stepping the environments.
    pub rollout_env_steps_per_sec: f64,
}

/// Result of `trainer bench train`: a learner beside a baseline learner,
/// measured in the same process.
#[derive(Clone, Debug, Serialize)]
pub struct TrainBench {
    /// The learner measured.
    #[serde(flatten)]
    pub learner: TrainRate,
    /// The baseline, trained the same number of episodes.
    pub baseline: TrainRate,
    /// `learner.env_steps_per_sec / baseline.env_steps_per_sec`.
    pub speedup_vs_baseline: f64,
    /// The same ratio for the rollout phase alone.
    pub rollout_speedup_vs_baseline: f64,
    /// Where the learner's run spent its time (`--profile`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<fmaac_learn::profile::Profile>,
}

/// Trains `cfg` (into a temporary run folder, removed afterwards) and
/// reports its rates.
pub fn train_rate(cfg: &crate::train::TrainConfig, device: &burn::tensor::Device) -> Result<TrainRate> {
    let dir = std::env::temp_dir().join(format!("fmaac-bench-train-{}-{}", cfg.algo.name(), std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let opts = crate::train::RunOptions::new(false, false, device.clone());
    let start = Instant::now();
    let run = crate::train::train(&dir, cfg.clone(), None, &opts);
    let seconds = start.elapsed().as_secs_f64();
    std::fs::remove_dir_all(&dir).ok();
    let run = run?;
    Ok(TrainRate {
        algo: cfg.algo.name().into(),
        episodes: run.episodes,
        env_steps: run.env_steps,
        updates: run.updates,
        seconds,
        env_steps_per_sec: run.env_steps as f64 / seconds.max(1e-9),
        rollout_env_steps_per_sec: run.env_steps as f64 / run.rollout_seconds.max(1e-9),
    })
}

/// `learner` and `baseline` each trained `episodes` episodes of the
/// default protocol (`configs/default.toml`: its decision
/// period, environments, update cadence and batch) on `env`, one after the
/// other; with `profile`, the learner's run is profiled
/// ([`fmaac_learn::profile`]).
pub fn train(
    learner: crate::train::Algo,
    baseline: crate::train::Algo,
    env: &EnvConfig,
    episodes: u64,
    device: &burn::tensor::Device,
    profile: bool,
) -> Result<TrainBench> {
    let config = |algo| {
        let mut c = crate::train::TrainConfig::default_protocol(algo);
        let pair_drives_cube = env.pair_drives_cube || c.env.pair_drives_cube;
        c.env = EnvConfig { obs_scaling: fmaac_core::ObsScaling::Scaled, pair_drives_cube, ..env.clone() };
        c.episodes = episodes;
        c.checkpoint_every = episodes.max(1);
        c
    };
    fmaac_learn::profile::start(profile);
    let learner = train_rate(&config(learner), device);
    let profile = learner.as_ref().ok().filter(|_| profile).map(|r| fmaac_learn::profile::report(r.seconds));
    fmaac_learn::profile::start(false);
    let learner = learner?;
    let baseline = train_rate(&config(baseline), device)?;
    Ok(TrainBench {
        profile,
        speedup_vs_baseline: learner.env_steps_per_sec / baseline.env_steps_per_sec.max(1e-9),
        rollout_speedup_vs_baseline: learner.rollout_env_steps_per_sec / baseline.rollout_env_steps_per_sec.max(1e-9),
        learner,
        baseline,
    })
}
