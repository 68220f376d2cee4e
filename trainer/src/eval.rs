//! `trainer eval`: play whole episodes with a policy and summarise them.

use std::path::PathBuf;
use std::str::FromStr;

use anyhow::{Context, Result, bail};
use fmaac_core::policy_file::EvalSummary;
use fmaac_core::sensors::Scale;
use fmaac_core::{
    ActMode, Action, ConstantPolicy, Env, EnvConfig, HeuristicPolicy, NeuralPolicy, Policy, PolicyFile, RandomPolicy,
};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use fmaac_learn::stats::Summary;

/// Which policy to evaluate, as named on the command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PolicySpec {
    /// Uniformly random actions.
    Random,
    /// The scripted planner.
    Planner,
    /// One action every step (`constant:down`): the floor that shows a
    /// learner reads its observations.
    Constant(Action),
    /// A policy file.
    File(PathBuf),
}

impl FromStr for PolicySpec {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "random" => Ok(Self::Random),
            // `heuristic`: the planner's name in earlier versions.
            "planner" | "heuristic" => Ok(Self::Planner),
            "" => bail!("empty policy: expected \"random\", \"planner\", \"constant:ACTION\" or a policy file path"),
            s if s.starts_with("constant:") => {
                let name = &s["constant:".len()..];
                Action::from_name(name).map(Self::Constant).with_context(|| {
                    let names: Vec<_> = Action::ALL.iter().map(|a| a.name()).collect();
                    format!("unknown action {name:?} in {s:?}: expected one of {}", names.join(", "))
                })
            }
            path => Ok(Self::File(PathBuf::from(path))),
        }
    }
}

/// A policy ready to build per episode.
#[derive(Clone, Debug)]
pub enum LoadedPolicy {
    /// Uniformly random actions.
    Random,
    /// The scripted planner.
    Planner,
    /// One action every step.
    Constant(Action),
    /// Trained actors, with the name of their file.
    Neural(String, Box<PolicyFile>),
}

impl PolicySpec {
    /// Loads the policy (reading and validating a file).
    pub fn load(&self) -> Result<LoadedPolicy> {
        Ok(match self {
            Self::Random => LoadedPolicy::Random,
            Self::Planner => LoadedPolicy::Planner,
            Self::Constant(a) => LoadedPolicy::Constant(*a),
            Self::File(path) => {
                LoadedPolicy::Neural(path.display().to_string(), Box::new(crate::io::read_policy(path)?))
            }
        })
    }
}

impl PolicySpec {
    /// A short label for tables and figures: `random`, `planner`, the
    /// run folder of a `policy.safetensors`, or else the file's stem.
    pub fn label(&self) -> String {
        match self {
            Self::Random => "random".into(),
            Self::Planner => "planner".into(),
            Self::Constant(a) => format!("constant:{}", a.name()),
            Self::File(path) => {
                let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                let parent = path.parent().and_then(|p| p.file_name()).map(|s| s.to_string_lossy().into_owned());
                match parent {
                    Some(run) if stem == "policy" => run,
                    _ => stem,
                }
            }
        }
    }
}

impl LoadedPolicy {
    fn name(&self) -> String {
        match self {
            Self::Random => "random".into(),
            Self::Planner => "planner".into(),
            Self::Constant(a) => format!("constant:{}", a.name()),
            Self::Neural(path, _) => path.clone(),
        }
    }

    /// The environment this policy can drive: a file's actors need their
    /// RADAR slot count and observation scaling, whatever the team size.
    pub fn adapt(&self, cfg: EnvConfig) -> Result<EnvConfig> {
        match self {
            Self::Neural(path, file) => {
                let adapted = file.adapt_env(cfg);
                adapted.validate().with_context(|| format!("environment for policy {path}"))?;
                file.check_env(&adapted).with_context(|| format!("policy {path}"))?;
                Ok(adapted)
            }
            _ => Ok(cfg),
        }
    }

    /// Physics steps per decision: a file's recorded period (as it was
    /// trained), every step for the planner and random play.
    pub fn decision_period(&self) -> u32 {
        match self {
            Self::Neural(_, file) => file.meta.decision_period,
            _ => 1,
        }
    }

    fn build(&self, cfg: &EnvConfig) -> Box<dyn Policy + Send> {
        match self {
            Self::Random => Box::new(RandomPolicy),
            Self::Planner => Box::new(HeuristicPolicy::new(Scale::for_config(cfg))),
            Self::Constant(a) => Box::new(ConstantPolicy(*a)),
            Self::Neural(_, file) => Box::new(NeuralPolicy::new(file.actors.clone())),
        }
    }
}

/// The metrics of one evaluation episode (core's, shared with the
/// playground's evaluation).
pub use fmaac_core::EpisodeResult;

/// Plays one episode of `cfg.episode_len` physics steps from `seed`, the
/// policy deciding every `period` steps.
pub fn run_episode(
    cfg: &EnvConfig,
    policy: &mut dyn Policy,
    mode: ActMode,
    seed: u64,
    period: u32,
) -> Result<EpisodeResult> {
    Ok(run_classified(cfg, policy, mode, seed, period)?.0)
}

/// [`run_episode`], with the episode's collisions by what was hit.
pub fn run_classified(
    cfg: &EnvConfig,
    policy: &mut dyn Policy,
    mode: ActMode,
    seed: u64,
    period: u32,
) -> Result<(EpisodeResult, CollisionKinds)> {
    let mut env = Env::new(cfg.clone())?;
    let mut kinds = Classifier::default();
    fmaac_core::policy::play_episode_watched(&mut env, policy, mode, seed, period, &mut |env| kinds.watch(env))?;
    Ok((EpisodeResult::of(seed, env.metrics()), kinds.kinds))
}

/// An episode's collisions (the paper's count: every contact that begins,
/// per UAV charged) by what was hit: a building, the other holder of the
/// big cargo the UAV carries, or any other UAV.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct CollisionKinds {
    /// With a building.
    pub building: u32,
    /// Between the two holders of one big cargo.
    pub pair: u32,
    /// With another UAV.
    pub uav: u32,
}

impl CollisionKinds {
    /// All of them: the episode's collisions.
    pub fn total(&self) -> u32 {
        self.building + self.pair + self.uav
    }
}

/// Classifies each step's collisions by the cargo the UAVs held when the
/// step began (contacts are resolved before pick-ups and deliveries).
#[derive(Default)]
struct Classifier {
    /// The cargo each UAV held before the step being watched.
    holds: Option<Vec<Option<fmaac_core::world::CargoId>>>,
    kinds: CollisionKinds,
}

impl Classifier {
    fn watch(&mut self, env: &Env) {
        use fmaac_core::Event;
        use fmaac_core::collision::Obstacle;
        if let Some(holds) = &self.holds {
            for e in env.events() {
                if let Event::Collision { uav, with } = *e {
                    match with {
                        Obstacle::Building(_) => self.kinds.building += 1,
                        Obstacle::Uav(j) if holds[uav].is_some() && holds[uav] == holds[j] => self.kinds.pair += 1,
                        Obstacle::Uav(_) => self.kinds.uav += 1,
                    }
                }
            }
        }
        self.holds = Some(env.world().uavs.iter().map(|u| u.holding.map(|h| h.cargo)).collect());
    }
}

/// Summaries of every metric over the episodes.
#[derive(Clone, Debug, Serialize)]
pub struct MetricSummaries {
    /// Score per episode.
    pub score: Summary,
    /// Small deliveries per episode.
    pub small: Summary,
    /// Big deliveries per episode.
    pub big: Summary,
    /// Movement (m) per episode.
    pub movement: Summary,
    /// Collisions per episode.
    pub collisions: Summary,
    /// Score per 1000 m per episode.
    pub score_per_1000m: Summary,
    /// Mean per-UAV return per episode.
    pub mean_return: Summary,
}

/// The result of `trainer eval`, as printed with `--json`.
#[derive(Clone, Debug, Serialize)]
pub struct EvalReport {
    /// Policy name.
    pub policy: String,
    /// Greedy or sampled actions.
    pub mode: &'static str,
    /// Seed of the first episode (episode i uses seed + i).
    pub seed: u64,
    /// The environment.
    pub env: EnvConfig,
    /// Episodes, steps and the mean of each metric (`score_mean`, ...), the
    /// summary a policy file stores.
    #[serde(flatten)]
    pub means: EvalSummary,
    /// Full summaries.
    pub summary: MetricSummaries,
    /// The mean per episode of each kind of collision (they add up to
    /// `collisions_mean`).
    pub collisions_by_kind: KindMeans,
    /// Every episode.
    pub per_episode: Vec<EpisodeResult>,
}

/// [`CollisionKinds`] averaged over episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct KindMeans {
    /// With a building.
    pub building: f64,
    /// Between the two holders of one big cargo.
    pub pair: f64,
    /// With another UAV.
    pub uav: f64,
}

/// Evaluates `spec` on `episodes` episodes (seeds `seed..seed + episodes`),
/// in parallel, with a progress bar on stderr.
pub fn evaluate(
    cfg: &EnvConfig,
    spec: &LoadedPolicy,
    mode: ActMode,
    episodes: usize,
    seed: u64,
    quiet: bool,
) -> Result<EvalReport> {
    let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(episodes as u64) };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} episodes, {elapsed} elapsed, eta {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(format!("eval {}", spec.name()));
    let results: Result<Vec<_>> = (0..episodes as u64)
        .into_par_iter()
        .map(|i| {
            let mut policy = spec.build(cfg);
            let r = run_classified(cfg, policy.as_mut(), mode, seed.wrapping_add(i), spec.decision_period());
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let (per_episode, kinds): (Vec<EpisodeResult>, Vec<CollisionKinds>) = results?.into_iter().unzip();
    let kind_mean =
        |f: fn(&CollisionKinds) -> u32| kinds.iter().map(|k| f(k) as f64).sum::<f64>() / kinds.len().max(1) as f64;
    let collisions_by_kind =
        KindMeans { building: kind_mean(|k| k.building), pair: kind_mean(|k| k.pair), uav: kind_mean(|k| k.uav) };
    let col = |f: fn(&EpisodeResult) -> f64| Summary::of(&per_episode.iter().map(f).collect::<Vec<_>>());
    let summary = MetricSummaries {
        score: col(|e| e.score),
        small: col(|e| e.small as f64),
        big: col(|e| e.big as f64),
        movement: col(|e| e.movement),
        collisions: col(|e| e.collisions as f64),
        score_per_1000m: col(|e| e.score_per_1000m),
        mean_return: col(|e| e.mean_return),
    };
    Ok(EvalReport {
        policy: spec.name(),
        // The random policy samples whatever the mode says.
        mode: match (spec, mode) {
            (LoadedPolicy::Random, _) | (_, ActMode::Sample) => "sample",
            (_, ActMode::Greedy) => "greedy",
        },
        seed,
        env: cfg.clone(),
        means: EvalSummary {
            episodes: episodes as u32,
            steps: cfg.episode_len,
            score_mean: summary.score.mean,
            small_mean: summary.small.mean,
            big_mean: summary.big.mean,
            movement_mean: summary.movement.mean,
            collisions_mean: summary.collisions.mean,
            score_per_1000m_mean: summary.score_per_1000m.mean,
        },
        summary,
        collisions_by_kind,
        per_episode,
    })
}

impl EvalReport {
    /// A human-readable table.
    pub fn to_table(&self) -> String {
        let mut s = format!(
            "policy {} ({}), {} episodes x {} steps, {} UAVs, seeds {}..{}\n",
            self.policy,
            self.mode,
            self.means.episodes,
            self.means.steps,
            self.env.num_agents,
            self.seed,
            self.seed.wrapping_add(self.means.episodes as u64)
        );
        s += &format!("{:<18}{:>10}{:>10}{:>10}{:>10}{:>10}\n", "metric", "mean", "std", "min", "median", "max");
        let rows: [(&str, &Summary); 7] = [
            ("score", &self.summary.score),
            ("small delivered", &self.summary.small),
            ("big delivered", &self.summary.big),
            ("movement (m)", &self.summary.movement),
            ("collisions", &self.summary.collisions),
            ("score / 1000 m", &self.summary.score_per_1000m),
            ("mean return", &self.summary.mean_return),
        ];
        for (name, m) in rows {
            s +=
                &format!("{name:<18}{:>10.2}{:>10.2}{:>10.2}{:>10.2}{:>10.2}\n", m.mean, m.std, m.min, m.median, m.max);
        }
        let k = &self.collisions_by_kind;
        s += &format!(
            "collisions by kind (mean): building {:.2}, carrying pair {:.2}, other UAV {:.2}\n",
            k.building, k.pair, k.uav
        );
        s
    }
}

/// Several policies' means on the same episodes, one row each: Score with
/// its standard deviation, small and big cargo, collisions, movement and
/// Score per 1000 m.
pub fn side_by_side(reports: &[(String, EvalReport)]) -> String {
    let mut s = format!(
        "{:<24}{:>16}{:>8}{:>8}{:>12}{:>26}{:>12}{:>10}\n",
        "policy", "Score", "small", "big", "collisions", "(building / pair / UAV)", "movement", "/1000 m"
    );
    for (label, r) in reports {
        let (m, k) = (&r.summary, &r.collisions_by_kind);
        s += &format!(
            "{label:<24}{:>16}{:>8.2}{:>8.2}{:>12.1}{:>26}{:>12.0}{:>10.2}\n",
            format!("{:.2} +- {:.2}", m.score.mean, m.score.std),
            m.small.mean,
            m.big.mean,
            m.collisions.mean,
            format!("{:.1} / {:.1} / {:.1}", k.building, k.pair, k.uav),
            m.movement.mean,
            m.score_per_1000m.mean
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two UAVs flown into each other: a collision of a carrying pair when
    /// they hold one cargo, of two UAVs otherwise; a UAV flown into a
    /// building, of a building.
    #[test]
    fn collisions_are_told_apart_by_what_the_uavs_held() {
        use fmaac_core::math::Vec3;
        use fmaac_core::world::{CargoKind, Carrier, Hold};
        // Flies UAV 0 right and UAV 1 left for `steps` steps from `at`.
        let fly = |env: &mut Env, at: [Vec3; 2], steps: usize, edit: &dyn Fn(&mut fmaac_core::world::World)| {
            let w = env.world_mut_for_tests();
            for (u, p) in w.uavs.iter_mut().zip(at) {
                (u.position, u.velocity) = (p, Vec3::ZERO);
            }
            edit(w);
            env.refresh_for_tests();
            let mut c = Classifier::default();
            c.watch(env);
            for _ in 0..steps {
                env.step(&[Action::Right, Action::Left]).unwrap();
                c.watch(env);
            }
            (c.kinds, env.metrics().collisions)
        };
        let open = || {
            let mut env = Env::new(EnvConfig { num_agents: 2, num_buildings: 0, ..EnvConfig::default() }).unwrap();
            env.reset(3);
            env
        };
        // Closing from 1.2 m apart, they touch on the third step.
        let apart = [Vec3::new(0.0, 8.0, 0.0), Vec3::new(1.2, 8.0, 0.0)];
        let pair = |w: &mut fmaac_core::world::World| {
            let big = w.cargo.iter_mut().find(|c| c.kind == CargoKind::Big).expect("a big cube waits");
            big.carrier = Carrier::Pair(0, 1);
            let hold = Some(Hold { kind: CargoKind::Big, cargo: big.id });
            (w.uavs[0].holding, w.uavs[1].holding) = (hold, hold);
        };
        assert_eq!(fly(&mut open(), apart, 3, &pair), (CollisionKinds { building: 0, pair: 2, uav: 0 }, 2));
        assert_eq!(fly(&mut open(), apart, 3, &|_| {}), (CollisionKinds { building: 0, pair: 0, uav: 2 }, 2));
        // UAV 0 flies right into a building's face from 0.3 m off it.
        let mut env = Env::new(EnvConfig { num_agents: 2, num_buildings: 1, ..EnvConfig::default() }).unwrap();
        env.reset(3);
        let b = env.world().buildings[0].aabb.center();
        let start = [Vec3::new(b.x - 0.5 - 0.42 - 0.3, 1.0, b.z), Vec3::new(b.x, 8.0, b.z)];
        let (kinds, total) = fly(&mut env, start, 10, &|_| {});
        assert_eq!((kinds, total), (CollisionKinds { building: 1, pair: 0, uav: 0 }, 1));
    }

    #[test]
    fn evaluation_is_deterministic_and_counts_what_happened() {
        let cfg = EnvConfig { episode_len: 200, ..EnvConfig::default() };
        let a = evaluate(&cfg, &LoadedPolicy::Random, ActMode::Greedy, 3, 5, true).unwrap();
        let b = evaluate(&cfg, &LoadedPolicy::Random, ActMode::Greedy, 3, 5, true).unwrap();
        assert_eq!(a.per_episode, b.per_episode);
        assert_eq!(a.per_episode.iter().map(|e| e.seed).collect::<Vec<_>>(), [5, 6, 7]);
        // Random UAVs always move: a 200-step episode flies some metres.
        assert!(a.means.movement_mean > 1.0, "{}", a.means.movement_mean);
        let json = serde_json::to_value(&a).unwrap();
        for key in ["score_mean", "small_mean", "big_mean", "movement_mean", "collisions_mean", "score_per_1000m_mean"]
        {
            assert!(json[key].is_number(), "{key}");
        }
        // The kinds of collision add up to the paper's count.
        let kinds = &a.collisions_by_kind;
        assert!((kinds.building + kinds.pair + kinds.uav - a.means.collisions_mean).abs() < 1e-9, "{kinds:?}");
        assert!("".parse::<PolicySpec>().is_err());
        let label = |s: &str| s.parse::<PolicySpec>().unwrap().label();
        assert_eq!(label("runs/fmaac-s1/policy.safetensors"), "fmaac-s1");
        assert_eq!(label("www/policies/maac.safetensors"), "maac");
        assert_eq!((label("planner"), label("heuristic")), ("planner".into(), "planner".into()));
        assert_eq!(label("constant:Down"), "constant:down");
        let err = "constant:sideways".parse::<PolicySpec>().unwrap_err().to_string();
        assert!(err.contains("sideways") && err.contains("hover, forward"), "{err}");
        let up = evaluate(&cfg, &LoadedPolicy::Constant(Action::Up), ActMode::Greedy, 1, 5, true).unwrap();
        assert_eq!((up.policy.as_str(), up.mode), ("constant:up", "greedy"));
        let missing: PolicySpec = "no/such/file.safetensors".parse().unwrap();
        let err = format!("{:#}", missing.load().unwrap_err());
        assert!(err.contains("no/such/file.safetensors"), "{err}");
    }
}
