//! `trainer`: the command line of fmaac.
//!
//! Subcommands: `train` runs a learner (one seed or several); `eval` plays
//! policies and summarises their episodes; `compare` puts runs side by
//! side; `experiment` runs one of the paper's experiments; `bench`
//! measures throughput; `imitate` distils the scripted planner into actors;
//! `diagnose` checks a run's critic against Monte-Carlo returns; `inspect`
//! and `policy-init` handle policy files.

use anyhow::Result;
use clap::{Parser, Subcommand};
use fmaac_core::nn::ActorArch;
use fmaac_core::{ActMode, ObsScaling};

use fmaac_trainer::env_args::EnvArgs;
use fmaac_trainer::eval::PolicySpec;
use fmaac_trainer::nets::critic::Dissimilarity;
use fmaac_trainer::train::many::{Job, Start};
use fmaac_trainer::train::{self, Algo, Hyper, RunOptions, TrainConfig};
use fmaac_trainer::{bench, eval, init, io};

mod alloc;

/// Train, evaluate and benchmark multi-UAV delivery policies (F-MAAC paper).
#[derive(Parser, Debug)]
#[command(name = "trainer", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Train F-MAAC, MAAC, MADDPG or DDPG: a run folder with the resolved config, a
    /// per-episode metrics log, checkpoints and the policy file.
    Train(Box<TrainArgs>),
    /// Evaluate a policy: episode metrics (Score, movement, collisions,
    /// Score per 1000 m), as a table or JSON.
    Eval(EvalArgs),
    /// Measure throughput.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Write a policy file of untrained actors (uniform initialisation), to
    /// wire up a consumer before any training.
    PolicyInit {
        /// Actor architecture, at the paper's sizes.
        #[arg(long, value_enum, default_value_t = ArchName::Fusion)]
        arch: ArchName,
        /// Initialisation seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Where to write the file.
        #[arg(long)]
        out: std::path::PathBuf,
        #[command(flatten)]
        env: EnvArgs,
    },
    /// Compare runs: reward curves (Fig. 9 / 10 style, mean and 95% band
    /// over seeds), each run's policy evaluated (Table 7 style markdown
    /// table, Fig. 11 box plots), all written into --out.
    Compare(CompareArgs),
    /// Run one of the paper's experiments: train every learner on every
    /// seed (resuming what is there), then compare. Re-run to continue.
    Experiment(ExperimentArgs),
    /// Distil the scripted planner into actors (behaviour cloning, DAgger
    /// rounds): a policy file to start `train --init-actors` from.
    Imitate(ImitateArgs),
    /// Validate a policy file and print its metadata as JSON.
    Inspect {
        /// The policy file.
        policy: std::path::PathBuf,
    },
    /// Compare a run's critic with Monte-Carlo returns of its current
    /// actors on the same states (MAAC, F-MAAC): bias, error, correlation.
    Diagnose {
        /// The run folder (config.json, checkpoint.safetensors,
        /// metrics.jsonl).
        run: std::path::PathBuf,
        /// Episodes played to find states.
        #[arg(long, default_value_t = 4)]
        episodes: usize,
        /// States per episode.
        #[arg(long, default_value_t = 8)]
        states: usize,
        /// Monte-Carlo rollouts per state.
        #[arg(long, default_value_t = 8)]
        rollouts: usize,
        /// Seed of the episodes and rollouts.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// A checkpoint the run kept (RUN/checkpoints/episode-N.safetensors,
        /// see --keep-checkpoints-every) instead of its latest.
        #[arg(long, value_name = "FILE")]
        checkpoint: Option<std::path::PathBuf>,
        /// Print the report, every sample included, as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write the policy file of a checkpoint a run kept
    /// (--keep-checkpoints-every), so its actors at that episode can be
    /// evaluated (`trainer eval`, `trainer compare`) or watched.
    Export {
        /// The run folder (config.json).
        run: std::path::PathBuf,
        /// The checkpoint (RUN/checkpoints/episode-N.safetensors, or the
        /// run's checkpoint.safetensors).
        #[arg(long, value_name = "FILE")]
        checkpoint: std::path::PathBuf,
        /// Where to write the policy file (refused if it exists).
        #[arg(long, value_name = "FILE")]
        out: std::path::PathBuf,
    },
    /// Choose a run's checkpoint on validation episodes: evaluate every
    /// checkpoint it kept (--keep-checkpoints-every) and its latest, greedily,
    /// on episodes far from the paper's test seeds, and write the policy file
    /// of the one with the highest Score (within --max-collisions), so the
    /// paper's protocol can then test it without having chosen it.
    Select(SelectArgs),
    /// Summarise runs' training from their metrics.jsonl: episodes,
    /// updates, wall time, when they first delivered, and their last
    /// episodes' small and big cargo, collisions and reward (a markdown
    /// table, the one in docs/results).
    Summarize {
        /// Run folders.
        #[arg(required = true)]
        runs: Vec<std::path::PathBuf>,
        /// Episodes at the end of each run to average.
        #[arg(long, default_value_t = 200)]
        last: usize,
        /// Print JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
}

#[derive(clap::Args, Debug)]
struct TrainArgs {
    /// The learner.
    #[arg(long, value_enum, default_value_t = Algo::Fmaac)]
    algo: Algo,
    /// The settings every other flag starts from: `five-uav-pairdrive`
    /// (the best 5-UAV protocol so far: `five-uav-pairs` with
    /// --pair-drives-cube, --team-reward 0 and --keep-checkpoints-every
    /// 250, the run's choice among them tested at its end
    /// (--final-select); 10 000 episodes, 25-70 minutes of one core by
    /// learner and host),
    /// `paper` (Table 5 and the reference code: 20 000 episodes),
    /// `five-uav` (the protocol that first learned the 5-UAV scene here: a
    /// decision every 5 steps, team reward 0.5, 3-step targets, shared
    /// parameters, a learned temperature, 4500 episodes; see docs/results)
    /// or `five-uav-pairs` (`five-uav` with --big-bonus 20, a collision
    /// charge of 60 from episode 3000 grown over 1500, and 10 000
    /// episodes). The defaults the other flags name are `paper`'s; a flag
    /// left out takes the preset's value.
    #[arg(long, value_enum, default_value_t = Preset::FiveUavPairdrive)]
    preset: Preset,
    /// Run folder: config.json, metrics.jsonl, checkpoint.safetensors,
    /// policy.safetensors (and, with kept checkpoints, checkpoints/,
    /// selected.safetensors, selection.md) [default: runs/ALGO-sSEED].
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Continue the run in --out from its last checkpoint, with its own
    /// config (only --episodes may change it).
    #[arg(long)]
    resume: bool,
    /// Episodes to train in total [default: the preset's; `paper`: 20000].
    #[arg(long)]
    episodes: Option<u64>,
    /// Steps per training episode [default: 1000].
    #[arg(long)]
    episode_len: Option<u32>,
    /// Seed of the run [default: 1].
    #[arg(long, conflicts_with = "seeds")]
    seed: Option<u64>,
    /// Several runs, one per seed (comma-separated), each in its own
    /// folder: runs/ALGO-sSEED, or --out/ALGO-sSEED.
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    seeds: Vec<u64>,
    /// With --seeds: runs trained at once (1: one after another).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Environments stepped together [default: 1; the reference MAAC: 12].
    #[arg(long)]
    envs: Option<usize>,
    /// Environment steps between update cycles [default: 250; MADDPG,
    /// DDPG: 100].
    #[arg(long)]
    steps_per_update: Option<usize>,
    /// Updates per cycle [default: 2; MADDPG, DDPG: 1].
    #[arg(long)]
    updates_per_cycle: Option<usize>,
    /// Minibatch size [default: 1024].
    #[arg(long)]
    batch: Option<usize>,
    /// Replay capacity [default: 1000000].
    #[arg(long)]
    buffer: Option<usize>,
    /// Episodes between checkpoints [default: 25].
    #[arg(long)]
    checkpoint_every: Option<u64>,
    /// Episodes between checkpoints kept in the run's checkpoints/ folder
    /// beside the latest, for `--final-select`, `trainer select` and
    /// `trainer diagnose --checkpoint` [default: 250 in the default preset;
    /// 0, only the latest, in the others].
    #[arg(long, value_name = "EPISODES")]
    keep_checkpoints_every: Option<u64>,
    /// F-MAAC's dissimilarity layer: eq. 16 as written (`paper`), on
    /// encodings before the activation (`pre-activation`), on encodings
    /// minus their mean over the state's agents (`centred`), or `off`
    /// [default: pre-activation for fmaac, off for maac].
    #[arg(long, value_enum)]
    dissimilarity: Option<Dissimilarity>,
    /// Discount [default: 0.99; MADDPG, DDPG: 0.95].
    #[arg(long)]
    gamma: Option<f64>,
    /// Soft-update rate [default: 0.001; MADDPG, DDPG: 0.01].
    #[arg(long)]
    tau: Option<f64>,
    /// Critic learning rate [default: 0.001; MADDPG, DDPG: 0.01].
    #[arg(long)]
    lr_critic: Option<f64>,
    /// Actor learning rate [default: 0.001; MADDPG, DDPG: 0.01].
    #[arg(long)]
    lr_actor: Option<f64>,
    /// MAAC / F-MAAC: the critic's Adam weight decay, added to its
    /// gradients as the reference does [default: 0.001].
    #[arg(long)]
    critic_weight_decay: Option<f64>,
    /// MAAC / F-MAAC: the weight of the attention regulariser [default:
    /// 0.001].
    #[arg(long)]
    attention_reg: Option<f64>,
    /// Reward scale (alpha = 1 / scale; MAAC, F-MAAC) [default: 100].
    #[arg(long)]
    reward_scale: Option<f64>,
    /// Critic width [default: 128].
    #[arg(long)]
    hidden: Option<usize>,
    /// Attention heads (MAAC, F-MAAC) [default: 4].
    #[arg(long)]
    heads: Option<usize>,
    /// Sample rewards as they are instead of normalised by the buffer's
    /// mean and std.
    #[arg(long)]
    raw_rewards: bool,
    /// Observations in world units instead of scaled (training scales them
    /// by default, even over a --config file, standing in for the
    /// reference's input batch norm).
    #[arg(long)]
    raw_obs: bool,
    /// Start the actors from this policy file's (e.g. what `trainer
    /// imitate` wrote) instead of a fresh initialisation; the critic starts
    /// fresh. A file with fewer actors than UAVs lends them round-robin.
    #[arg(long)]
    init_actors: Option<std::path::PathBuf>,
    /// Planner-guided exploration: the scripted planner flies this many of
    /// the --envs environments, so the replay buffer holds deliveries from
    /// the start; their episodes are logged with `"guided": true` and left
    /// out of curves [default: 0, the paper's protocol].
    #[arg(long)]
    guide_envs: Option<usize>,
    /// With --guide-envs: stop guiding at this episode [default: never].
    #[arg(long)]
    guide_episodes: Option<u64>,
    /// Updates during which the actors keep their starting parameters
    /// while the fresh critic learns their values (for --init-actors)
    /// [default: 0].
    #[arg(long)]
    actor_warmup: Option<u64>,
    /// Physics steps per decision: the actors act every K steps and hold
    /// the action; a transition sums the held rewards, --steps-per-update
    /// counts decisions and --gamma discounts per decision. Recorded in
    /// the policy file [default: 1, the paper's].
    #[arg(long, value_name = "K")]
    decision_period: Option<u32>,
    /// Decisions per target (n-step returns) [default: 1].
    #[arg(long, value_name = "N")]
    n_step: Option<usize>,
    /// Team reward mixing: each UAV learns from (1 - W) r_i + W mean_j r_j
    /// [default: 0, individual rewards].
    #[arg(long, value_name = "W")]
    team_reward: Option<f64>,
    /// A training-only charge per collision, on top of the env's -10;
    /// evaluation still scores the env's own rewards. 0 switches off a
    /// preset's charge with its schedule [default: 0].
    #[arg(long, value_name = "C")]
    collision_penalty: Option<f64>,
    /// The first episode (0-based) that pays --collision-penalty
    /// [default: 0, from the start].
    #[arg(long, value_name = "EPISODE")]
    collision_penalty_from: Option<u64>,
    /// Episodes over which the charge grows linearly to
    /// --collision-penalty [default: 0, at once].
    #[arg(long, value_name = "EPISODES")]
    collision_penalty_ramp: Option<u64>,
    /// A training-only bonus to each holder of a big cube when a partner
    /// joins and again on delivery, on top of the env's rewards; evaluation
    /// still scores the env's own [default: 0].
    #[arg(long, value_name = "B")]
    big_bonus: Option<f64>,
    /// Small cargo per training episode instead of the env's --max-small:
    /// training episodes end with only big cargo left, as long evaluations
    /// do; the final evaluation and the policy file keep the env's
    /// [default: the env's].
    #[arg(long, value_name = "N")]
    train_max_small: Option<u32>,
    /// Parameter sharing (MAAC, F-MAAC): one actor for every UAV (its
    /// policy file drives any team size) and the critic's per-agent parts
    /// shared.
    #[arg(long)]
    share: bool,
    /// One actor and critic part per UAV, as in the paper, where the preset
    /// shares them (MAAC, F-MAAC): the ablation's "sharing off".
    #[arg(long, conflicts_with = "share")]
    no_share: bool,
    /// Learn the entropy weight alpha toward this mean policy entropy in
    /// nats (MAAC, F-MAAC; ln 7 = 1.95 is uniform) [default: fixed alpha
    /// = 1 / reward scale].
    #[arg(long, value_name = "NATS")]
    target_entropy: Option<f64>,
    /// Keep alpha fixed at 1 / reward scale, as in the paper, where the
    /// preset learns it (MAAC, F-MAAC): the ablation's "temperature fixed".
    #[arg(long, conflicts_with = "target_entropy")]
    fixed_temperature: bool,
    /// The shared actor of MAPPO and IPPO: `maac` (the MLP) or `fusion`
    /// (F-MAAC's sensor fusion) [default: maac].
    #[arg(long, value_enum)]
    actor: Option<ArchName>,
    /// PPO: decisions per environment in one rollout segment [default: 25].
    #[arg(long)]
    rollout_len: Option<usize>,
    /// PPO: passes over each segment [default: 10].
    #[arg(long)]
    epochs: Option<usize>,
    /// PPO: minibatches per pass [default: 1].
    #[arg(long)]
    minibatches: Option<usize>,
    /// PPO: the surrogate's and the value loss's clip range [default: 0.2].
    #[arg(long)]
    clip: Option<f64>,
    /// PPO: GAE's lambda [default: 0.95].
    #[arg(long)]
    gae_lambda: Option<f64>,
    /// PPO: entropy bonus weight [default: 0.01].
    #[arg(long)]
    entropy_coef: Option<f64>,
    /// Where the networks train: `cpu` (burn's flex backend) or `wgpu`
    /// (a GPU, in a build with `--features wgpu`).
    #[arg(long, default_value = "cpu")]
    device: String,
    /// When the run ends: evaluate its policy with the paper's protocol on
    /// this many 3000-step episodes beside the planner and random play,
    /// and store the result in the policy file (0: skip) [one run only].
    #[arg(long, default_value_t = 100)]
    final_eval: usize,
    /// When the run ends and it kept checkpoints (`--keep-checkpoints-every`;
    /// the default preset keeps one every 250 episodes): choose among them,
    /// as `trainer select --max-collisions C` does on as many validation
    /// episodes as --final-eval's test episodes (its seeds, far from those),
    /// the highest Score with at most C collisions per episode,
    /// write it to selected.safetensors and selection.md in the run folder,
    /// and give that file the final evaluation instead of the last policy
    /// (`off`: the last policy) [one run only].
    #[arg(long, value_name = "C", default_value = "30")]
    final_select: SelectCap,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    env: EnvArgs,
}

/// `--final-select`: a collision cap, or `off`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SelectCap(Option<f64>);

impl std::str::FromStr for SelectCap {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        if s == "off" {
            return Ok(Self(None));
        }
        match s.parse::<f64>() {
            Ok(c) if c >= 0.0 && c.is_finite() => Ok(Self(Some(c))),
            _ => Err(format!("{s:?} is neither `off` nor a number of collisions of at least 0")),
        }
    }
}

/// Where `train`'s settings start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Preset {
    /// The paper's protocol.
    Paper,
    /// `TrainConfig::five_uav`.
    FiveUav,
    /// `TrainConfig::five_uav_pairs`: `five-uav` with the big-cargo bonus,
    /// the late collision price of 60 and 10 000 episodes.
    FiveUavPairs,
    /// `TrainConfig::five_uav_pairdrive`: `five-uav-pairs` with
    /// --pair-drives-cube, --team-reward 0 and --keep-checkpoints-every 250
    /// (the default).
    FiveUavPairdrive,
}

impl Preset {
    /// The preset's config for `algo`.
    fn config(self, algo: Algo) -> TrainConfig {
        match self {
            Preset::Paper => TrainConfig::paper(algo),
            Preset::FiveUav => TrainConfig::five_uav(algo),
            Preset::FiveUavPairs => TrainConfig::five_uav_pairs(algo),
            Preset::FiveUavPairdrive => TrainConfig::five_uav_pairdrive(algo),
        }
    }
}

impl TrainArgs {
    /// The preset's config for the algorithm, with every flag applied.
    fn config(&self) -> Result<TrainConfig> {
        let mut c = self.preset.config(self.algo);
        let mut env = self.env.resolve(self.episode_len)?;
        // The scene comes from the flags; a preset's reward lever stays on.
        env.pair_drives_cube |= c.env.pair_drives_cube;
        // Training scales observations (whatever a --config file says)
        // unless told otherwise: the stand-in for the reference's batch norm.
        env.obs_scaling = if self.raw_obs { ObsScaling::Raw } else { ObsScaling::Scaled };
        c.env = env;
        macro_rules! set {
            ($field:ident <- $flag:ident) => {
                if let Some(v) = self.$flag {
                    c.$field = v;
                }
            };
            ($field:ident <- $flag:ident in $h:ident) => {
                if let Some(v) = self.$flag {
                    $h.$field = v;
                }
            };
        }
        set!(episodes <- episodes);
        set!(seed <- seed);
        set!(envs <- envs);
        set!(steps_per_update <- steps_per_update);
        set!(updates_per_cycle <- updates_per_cycle);
        set!(batch <- batch);
        set!(buffer <- buffer);
        set!(checkpoint_every <- checkpoint_every);
        set!(keep_checkpoints_every <- keep_checkpoints_every);
        let ppo_flags = [
            ("--actor", self.actor.is_some()),
            ("--rollout-len", self.rollout_len.is_some()),
            ("--epochs", self.epochs.is_some()),
            ("--minibatches", self.minibatches.is_some()),
            ("--clip", self.clip.is_some()),
            ("--gae-lambda", self.gae_lambda.is_some()),
            ("--entropy-coef", self.entropy_coef.is_some()),
        ];
        if !self.algo.is_on_policy()
            && let Some((flag, _)) = ppo_flags.iter().find(|f| f.1)
        {
            anyhow::bail!("{flag} is a MAPPO / IPPO setting; {} has none", self.algo.name());
        }
        match &mut c.hyper {
            Hyper::Ppo(h) => {
                let replay_only = [
                    ("--dissimilarity", self.dissimilarity.is_some()),
                    ("--reward-scale", self.reward_scale.is_some()),
                    ("--heads", self.heads.is_some()),
                    ("--tau", self.tau.is_some()),
                    ("--critic-weight-decay", self.critic_weight_decay.is_some()),
                    ("--attention-reg", self.attention_reg.is_some()),
                    ("--target-entropy", self.target_entropy.is_some()),
                    ("--fixed-temperature", self.fixed_temperature),
                    ("--share (MAPPO's one actor is always shared)", self.share),
                    ("--no-share (MAPPO's one actor is always shared)", self.no_share),
                    ("--steps-per-update", self.steps_per_update.is_some()),
                    ("--updates-per-cycle", self.updates_per_cycle.is_some()),
                    ("--batch", self.batch.is_some()),
                    ("--buffer", self.buffer.is_some()),
                    ("--raw-rewards", self.raw_rewards),
                ];
                if let Some((flag, _)) = replay_only.iter().find(|f| f.1) {
                    anyhow::bail!("{flag} is a replay learners' setting; {} has none", self.algo.name());
                }
                if let Some(a) = self.actor {
                    h.actor = arch_of(a).0;
                }
                set!(gamma <- gamma in h);
                set!(lr_critic <- lr_critic in h);
                set!(lr_actor <- lr_actor in h);
                set!(value_hidden <- hidden in h);
                set!(rollout_len <- rollout_len in h);
                set!(epochs <- epochs in h);
                set!(minibatches <- minibatches in h);
                set!(clip <- clip in h);
                set!(gae_lambda <- gae_lambda in h);
                set!(entropy_coef <- entropy_coef in h);
            }
            Hyper::Maac(h) => {
                set!(dissimilarity <- dissimilarity in h);
                set!(gamma <- gamma in h);
                set!(tau <- tau in h);
                set!(lr_critic <- lr_critic in h);
                set!(lr_actor <- lr_actor in h);
                set!(reward_scale <- reward_scale in h);
                set!(hidden <- hidden in h);
                set!(heads <- heads in h);
                set!(critic_weight_decay <- critic_weight_decay in h);
                set!(attention_reg <- attention_reg in h);
                h.shared = (h.shared || self.share) && !self.no_share;
                if self.target_entropy.is_some() {
                    h.target_entropy = self.target_entropy;
                }
                if self.fixed_temperature {
                    h.target_entropy = None;
                }
            }
            Hyper::Ddpg(h) => {
                let maac_only = [
                    ("--dissimilarity", self.dissimilarity.is_some()),
                    ("--reward-scale", self.reward_scale.is_some()),
                    ("--heads", self.heads.is_some()),
                    ("--share", self.share),
                    ("--no-share", self.no_share),
                    ("--target-entropy", self.target_entropy.is_some()),
                    ("--fixed-temperature", self.fixed_temperature),
                    ("--critic-weight-decay", self.critic_weight_decay.is_some()),
                    ("--attention-reg", self.attention_reg.is_some()),
                ];
                if let Some((flag, _)) = maac_only.iter().find(|f| f.1) {
                    anyhow::bail!("{flag} is a MAAC / F-MAAC setting; {} has none", self.algo.name());
                }
                set!(gamma <- gamma in h);
                set!(tau <- tau in h);
                set!(lr_critic <- lr_critic in h);
                set!(lr_actor <- lr_actor in h);
                set!(hidden <- hidden in h);
            }
        }
        c.normalise_rewards = !self.raw_rewards;
        c.init_actors = self.init_actors.clone();
        set!(guide_envs <- guide_envs);
        c.guide_episodes = self.guide_episodes;
        set!(actor_warmup <- actor_warmup);
        set!(decision_period <- decision_period);
        set!(n_step <- n_step);
        set!(team_reward <- team_reward);
        set!(collision_penalty <- collision_penalty);
        set!(collision_penalty_from <- collision_penalty_from);
        set!(collision_penalty_ramp <- collision_penalty_ramp);
        // `--collision-penalty 0` switches the preset's charge off, its
        // schedule with it, unless the schedule is asked for as well (which
        // `validate` then refuses).
        if self.collision_penalty == Some(0.0) {
            c.collision_penalty_from = self.collision_penalty_from.unwrap_or(0);
            c.collision_penalty_ramp = self.collision_penalty_ramp.unwrap_or(0);
        }
        set!(big_bonus <- big_bonus);
        if self.train_max_small.is_some() {
            c.train_max_small = self.train_max_small;
        }
        c.validate()?;
        Ok(c)
    }
}

#[derive(clap::Args, Debug)]
struct ImitateArgs {
    /// Actor architecture (fusion: F-MAAC's; maac: MAAC's MLP).
    #[arg(long, value_enum, default_value_t = ArchName::Fusion)]
    arch: ArchName,
    /// Where to write the policy file.
    #[arg(long)]
    out: std::path::PathBuf,
    /// Gathering rounds; the first flies the planner alone, later ones
    /// mix in the actors (DAgger).
    #[arg(long, default_value_t = 4)]
    rounds: usize,
    /// Episodes gathered per round.
    #[arg(long, default_value_t = 8)]
    episodes: usize,
    /// Steps per episode.
    #[arg(long, default_value_t = 1000)]
    episode_len: u32,
    /// Adam steps per round.
    #[arg(long, default_value_t = 1500)]
    updates: usize,
    /// Observations per agent in a minibatch.
    #[arg(long, default_value_t = 512)]
    batch: usize,
    /// Learning rate.
    #[arg(long, default_value_t = 1e-3)]
    lr: f64,
    /// Seed of the initialisation, layouts and sampling.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Observations in world units instead of scaled (as `train --raw-obs`).
    #[arg(long)]
    raw_obs: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    env: EnvArgs,
}

/// The paper's evaluation of a finished run's policy (greedy, on `base`
/// from [`final_scene`], seeds 0..episodes) beside the planner and random play on the same
/// episodes, stored in the policy file and printed with how to watch it.
fn final_eval(policy: &std::path::Path, base: &fmaac_core::EnvConfig, episodes: usize, quiet: bool) -> Result<()> {
    let mut reports = Vec::new();
    for spec in [eval::PolicySpec::File(policy.to_path_buf()), eval::PolicySpec::Heuristic, eval::PolicySpec::Random] {
        let loaded = spec.load()?;
        let cfg = loaded.adapt(base.clone())?;
        reports.push((spec.label(), eval::evaluate(&cfg, &loaded, ActMode::Greedy, episodes, 0, quiet)?));
    }
    let mut file = io::read_policy(policy)?;
    file.meta.eval = Some(reports[0].1.means.clone());
    io::write_policy(policy, &file)?;
    println!(
        "\nevaluation: {episodes} episodes x 3000 steps, greedy, seeds 0..{episodes}, {} UAVs\n{}",
        base.num_agents,
        eval::side_by_side(&reports)
    );
    println!(
        "watch it in the playground: scripts/build-web && scripts/serve-web, open http://localhost:8000/ and \
         load {} under \"Policy file\"",
        policy.display()
    );
    Ok(())
}

/// The scene of a finished run's choice and test: the run's, 3000 steps,
/// on the paper's rules (a file trained with an observation lever turns it
/// back on for its own actors only).
fn final_scene(env: &fmaac_core::EnvConfig) -> fmaac_core::EnvConfig {
    fmaac_core::EnvConfig { episode_len: 3000, ..env.paper_rules() }
}

/// The run's checkpoint chosen on `episodes` validation episodes of `base`
/// from `trainer select`'s validation seed, or None if it kept none.
fn final_select(
    run: &std::path::Path,
    base: &fmaac_core::EnvConfig,
    cap: f64,
    episodes: usize,
    quiet: bool,
) -> Result<Option<std::path::PathBuf>> {
    use fmaac_trainer::train::select::{SelectOptions, VALIDATION_SEED, select_in_run};
    let opts = SelectOptions { episodes, seed: VALIDATION_SEED, max_collisions: Some(cap), from_episode: 0, quiet };
    if !quiet {
        eprintln!("choosing among the kept checkpoints on validation episodes (trainer select --max-collisions {cap})");
    }
    let Some((selection, path)) = select_in_run(run, base, &opts, &burn::tensor::Device::flex())? else {
        return Ok(None);
    };
    println!("\n{}", selection.to_markdown());
    println!("wrote {} (episode {})", path.display(), selection.candidates[selection.chosen].episodes);
    Ok(Some(path))
}

/// The burn device of a `--device` name.
fn device_of(name: &str) -> Result<burn::tensor::Device> {
    match name {
        "cpu" | "flex" => Ok(burn::tensor::Device::flex()),
        #[cfg(feature = "wgpu")]
        "wgpu" | "gpu" => Ok(burn::tensor::Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
        #[cfg(not(feature = "wgpu"))]
        "wgpu" | "gpu" => anyhow::bail!("this build has no GPU backend; build the trainer with `--features wgpu`"),
        other => anyhow::bail!("unknown --device {other:?}: `cpu` or `wgpu`"),
    }
}

#[derive(clap::Args, Debug)]
struct EvalArgs {
    /// The policy: `random`, `heuristic` (the scripted planner),
    /// `constant:ACTION` (one action every step: hover, forward, backward,
    /// right, left, up or down) or the path of a policy file. A file's actors set the RADAR slot count and
    /// observation scaling of the environment; more UAVs than actors reuse
    /// them round-robin. Repeat it to compare several on the same episodes.
    #[arg(long, default_values = ["random"])]
    policy: Vec<PolicySpec>,
    /// Episodes to play (the paper's protocol: 100).
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Steps per episode (the paper's protocol: 3000).
    #[arg(long, default_value_t = 3000)]
    steps: u32,
    /// Seed of the first episode; episode i uses seed + i.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Sample actions from the policy instead of taking the most probable.
    #[arg(long)]
    sample: bool,
    /// Print JSON instead of a table: the report of one policy, or an
    /// array of reports.
    #[arg(long)]
    json: bool,
    /// Also write into this folder `eval-LABEL.json` per policy and the
    /// box plots of Score, movement, collisions and Score per 1000 m
    /// (`boxplots.png`, `boxplots.svg`; the paper's Fig. 11).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    #[command(flatten)]
    env: EnvArgs,
}

#[derive(clap::Args, Debug)]
struct SelectArgs {
    /// The run folder (config.json, checkpoints/, checkpoint.safetensors).
    run: std::path::PathBuf,
    /// Where to write the chosen checkpoint's policy file (refused if it
    /// exists).
    #[arg(long, value_name = "FILE")]
    out: std::path::PathBuf,
    /// Only checkpoints whose mean collisions per validation episode are at
    /// most this may be chosen; if none is, the one with the fewest is,
    /// and the table says so [default: any].
    #[arg(long, value_name = "C")]
    max_collisions: Option<f64>,
    /// Leave out checkpoints of fewer training episodes.
    #[arg(long, value_name = "EPISODE", default_value_t = 0)]
    from_episode: u64,
    /// Validation episodes per checkpoint.
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Steps per validation episode.
    #[arg(long, default_value_t = 3000)]
    steps: u32,
    /// Seed of the first validation episode (the paper's test episodes are
    /// seeds 0-99).
    #[arg(long, default_value_t = fmaac_trainer::train::select::VALIDATION_SEED)]
    seed: u64,
    /// Print the selection as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    env: EnvArgs,
}

/// How `compare` and `experiment` smooth and evaluate.
#[derive(clap::Args, Debug)]
struct CompareFlags {
    /// Episodes in the moving average of the reward curves.
    #[arg(long, default_value_t = 100)]
    window: usize,
    /// The band around each learner's mean curve: `ci95` (95% confidence
    /// interval of the mean over seeds), `std` or `range` (lowest to
    /// highest seed).
    #[arg(long, value_enum, default_value_t = fmaac_trainer::compare::BandKind::Ci95)]
    band: fmaac_trainer::compare::BandKind,
    /// Evaluation episodes per run (the paper: 100; 0: curves only).
    #[arg(long, default_value_t = 100)]
    eval_episodes: usize,
    /// Steps per evaluation episode (the paper: 3000).
    #[arg(long, default_value_t = 3000)]
    eval_steps: u32,
    /// Seed of the first evaluation episode (the same episodes for every
    /// policy).
    #[arg(long, default_value_t = 1_000_000)]
    eval_seed: u64,
    /// Leave out the random and scripted-planner reference rows.
    #[arg(long)]
    no_references: bool,
}

impl CompareFlags {
    fn options(&self, quiet: bool) -> fmaac_trainer::compare::CompareOptions {
        fmaac_trainer::compare::CompareOptions {
            window: self.window,
            band: self.band,
            eval_episodes: self.eval_episodes,
            eval_steps: self.eval_steps,
            eval_seed: self.eval_seed,
            references: !self.no_references,
            quiet,
        }
    }
}

#[derive(clap::Args, Debug)]
struct CompareArgs {
    /// Run folders (from `trainer train`); runs of the same learner are
    /// its seeds.
    #[arg(required = true)]
    runs: Vec<std::path::PathBuf>,
    /// Where the figures, tables and evaluations go.
    #[arg(long)]
    out: std::path::PathBuf,
    #[command(flatten)]
    flags: CompareFlags,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Args, Debug)]
struct ExperimentArgs {
    /// Which experiment.
    #[arg(value_enum)]
    experiment: fmaac_trainer::experiment::Experiment,
    /// Training episodes per run [default: the paper's: 20000 for fig9,
    /// 150000 for fig10 and table7].
    #[arg(long)]
    episodes: Option<u64>,
    /// Seeds (comma-separated).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = [1, 2])]
    seeds: Vec<u64>,
    /// Steps per training episode.
    #[arg(long, default_value_t = 1000)]
    episode_len: u32,
    /// Environments stepped together per run (the paper's authors: 1).
    #[arg(long, default_value_t = 1)]
    envs: usize,
    /// Runs trained at once.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Learners to add to the experiment's own, comma-separated (e.g.
    /// `mappo,ippo`); on-policy ones keep their own --envs default.
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1..)]
    with: Vec<Algo>,
    /// Folder of the runs and results [default: runs/fig9; runs/fig10 for
    /// fig10 and table7, which share their runs].
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// `cpu` or `wgpu` (see `train --device`).
    #[arg(long, default_value = "cpu")]
    device: String,
    #[command(flatten)]
    flags: CompareFlags,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    env: EnvArgs,
}

/// Actor architectures `trainer bench actor` can time.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ArchName {
    /// The F-MAAC sensor-fusion actor.
    Fusion,
    /// The MAAC MLP actor.
    Maac,
}

#[derive(Subcommand, Debug)]
enum BenchCommand {
    /// Single-thread environment throughput with random actions,
    /// observations included.
    Env {
        /// Steps to time.
        #[arg(long, default_value_t = 300_000)]
        steps: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        env: EnvArgs,
    },
    /// Forward pass of every agent's actor (plain-Rust inference, batch of
    /// one per agent), against the textbook loop in the same run.
    Actor {
        /// Actor architecture, at the paper's sizes.
        #[arg(long, value_enum, default_value_t = ArchName::Fusion)]
        arch: ArchName,
        /// Agents, each with its own actor.
        #[arg(long, default_value_t = 5)]
        agents: usize,
        /// Forward passes to time.
        #[arg(long, default_value_t = 20_000)]
        iterations: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// A short training run of a learner beside a baseline learner, both
    /// of the default protocol (`five-uav-pairdrive`) on the same scene, in one process:
    /// environment steps per second end to end and in the rollout phase
    /// alone.
    Train {
        /// The learner.
        #[arg(long, value_enum, default_value_t = Algo::Mappo)]
        algo: Algo,
        /// The baseline learner.
        #[arg(long, value_enum, default_value_t = Algo::Fmaac)]
        baseline: Algo,
        /// Episodes each trains (1000 steps each).
        #[arg(long, default_value_t = 64)]
        episodes: u64,
        /// Also print where the learner's run spends its time: rollouts,
        /// inference, sampling, each part of the update, allocations.
        #[arg(long)]
        profile: bool,
        /// `cpu` or `wgpu` (see `train --device`).
        #[arg(long, default_value = "cpu")]
        device: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        env: EnvArgs,
    },
    /// One learner update (critic, all actors, targets) at the paper's
    /// shapes: 5 agents, 84-float observations, batch 1024; with its FLOPs,
    /// the GFLOP/s achieved and the machine's matrix-product peak measured
    /// in the same run.
    Update {
        /// The learner.
        #[arg(long, value_enum, default_value_t = Algo::Maac)]
        algo: Algo,
        /// Whose hyperparameters (`five-uav-pairdrive`: the default
        /// protocol's shared parameters and learned temperature).
        #[arg(long, value_enum, default_value_t = Preset::Paper)]
        preset: Preset,
        /// Minibatch size.
        #[arg(long, default_value_t = 1024)]
        batch: usize,
        /// Updates to time.
        #[arg(long, default_value_t = 20)]
        updates: usize,
        /// `cpu` or `wgpu` (see `train --device`).
        #[arg(long, default_value = "cpu")]
        device: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        env: EnvArgs,
    },
}

/// The architecture of a name, and the algorithm it belongs to.
fn arch_of(arch: ArchName) -> (ActorArch, &'static str) {
    match arch {
        ArchName::Fusion => (ActorArch::fusion(), "fmaac"),
        ArchName::Maac => (ActorArch::maac(), "maac"),
    }
}

/// The table (when there is one) and the files a comparison wrote.
fn print_comparison(report: &fmaac_trainer::compare::CompareReport) {
    print!("{}", report.table_markdown);
    for f in &report.files {
        eprintln!("wrote {}", f.display());
    }
}

fn main() -> Result<()> {
    alloc::keep_freed_memory();
    match Cli::parse().command {
        Command::Train(a) => {
            let device = device_of(&a.device)?;
            let cfg = a.config()?;
            if !a.seeds.is_empty() {
                let start = if a.resume { Start::Resume } else { Start::Fresh };
                let parent = a.out.clone().unwrap_or_else(|| "runs".into());
                let jobs: Vec<Job> = a
                    .seeds
                    .iter()
                    .map(|&seed| Job {
                        dir: parent.join(format!("{}-s{seed}", cfg.algo.name())),
                        config: TrainConfig { seed, ..cfg.clone() },
                        start,
                    })
                    .collect();
                for s in train::many::train_all(&jobs, a.jobs, !a.quiet, &device)? {
                    eprintln!(
                        "trained {} episodes in {:.0} s; recent mean episode reward {:.3}; policy: {}",
                        s.episodes,
                        s.wall_seconds,
                        s.recent_mean_reward,
                        s.policy.display()
                    );
                }
                return Ok(());
            }
            let opts = RunOptions::new(a.resume, !a.quiet, device);
            let out = a.out.clone().unwrap_or_else(|| format!("runs/{}-s{}", cfg.algo.name(), cfg.seed).into());
            let env = cfg.env.clone();
            let summary = train::train(&out, cfg, a.episodes, &opts)?;
            eprintln!(
                "trained {} episodes ({} env steps, {} updates) in {:.0} s; {:.0} env steps/s this session; recent mean episode reward {:.3}\npolicy: {}",
                summary.episodes,
                summary.env_steps,
                summary.updates,
                summary.wall_seconds,
                summary.env_steps_per_sec,
                summary.recent_mean_reward,
                summary.policy.display()
            );
            if a.final_eval > 0 {
                let scene = final_scene(&env);
                let chosen = match a.final_select.0 {
                    Some(cap) => final_select(&out, &scene, cap, a.final_eval, a.quiet)?,
                    None => None,
                };
                final_eval(chosen.as_deref().unwrap_or(&summary.policy), &scene, a.final_eval, a.quiet)?;
            }
        }
        Command::Eval(a) => {
            let mode = if a.sample { ActMode::Sample } else { ActMode::Greedy };
            let base = a.env.resolve(Some(a.steps))?;
            let mut reports = Vec::new();
            for spec in &a.policy {
                let policy = spec.load()?;
                let cfg = policy.adapt(base.clone())?;
                // Labels name the output files: make repeated ones distinct.
                let mut label = spec.label();
                let taken = |l: &str| reports.iter().any(|(r, _): &(String, _)| r == l);
                for k in 2.. {
                    if !taken(&label) {
                        break;
                    }
                    label = format!("{}-{k}", spec.label());
                }
                reports.push((label, eval::evaluate(&cfg, &policy, mode, a.episodes, a.seed, a.json)?));
            }
            if let Some(dir) = &a.out {
                for (label, r) in &reports {
                    io::write_atomic(
                        &dir.join(format!("eval-{label}.json")),
                        serde_json::to_string_pretty(r)?.as_bytes(),
                    )?;
                }
                let [png, svg] = fmaac_trainer::plot::box_plots(&dir.join("boxplots"), &reports)?;
                eprintln!(
                    "wrote {}, {} and {} evaluation(s) to {}",
                    png.display(),
                    svg.display(),
                    reports.len(),
                    dir.display()
                );
            }
            if a.json {
                let all: Vec<_> = reports.iter().map(|(_, r)| r).collect();
                let text = if all.len() == 1 {
                    serde_json::to_string_pretty(all[0])?
                } else {
                    serde_json::to_string_pretty(&all)?
                };
                println!("{text}");
            } else {
                for (_, r) in &reports {
                    print!("{}", r.to_table());
                }
            }
        }
        Command::Imitate(a) => {
            let mut env = a.env.resolve(Some(a.episode_len))?;
            env.obs_scaling = if a.raw_obs { ObsScaling::Raw } else { ObsScaling::Scaled };
            let cfg = fmaac_trainer::imitate::ImitateConfig {
                arch: arch_of(a.arch).0,
                env,
                rounds: a.rounds,
                episodes: a.episodes,
                updates: a.updates,
                batch: a.batch,
                lr: a.lr,
                seed: a.seed,
            };
            let (file, reports) = fmaac_trainer::imitate::imitate(&cfg, &burn::tensor::Device::flex(), !a.quiet)?;
            for r in &reports {
                eprintln!(
                    "round {}: {} samples per UAV, agreement before training {:.3}, after {:.3}, loss {:.4} (planner entropy {:.4}), Score per gathered episode {:.2}",
                    r.round, r.samples, r.agreement_before, r.agreement_after, r.loss, r.planner_entropy, r.score
                );
            }
            io::write_policy(&a.out, &file)?;
            eprintln!("wrote {}", a.out.display());
        }
        Command::Bench(BenchCommand::Env { steps, json, env }) => {
            let cfg = env.resolve(None)?;
            let b = bench::env(&cfg, steps)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b)?);
            } else {
                println!(
                    "env: {} UAVs, {} steps in {:.2} s on one thread\nenv_steps_per_sec {:.0}\nuav_steps_per_sec {:.0}\nmicros_per_step {:.2}",
                    b.agents, b.steps, b.seconds, b.env_steps_per_sec, b.uav_steps_per_sec, b.micros_per_step
                );
            }
        }
        Command::Bench(BenchCommand::Actor { arch, agents, iterations, json }) => {
            let (a, name) = arch_of(arch);
            let b = bench::actor(a, name, agents, iterations)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b)?);
            } else {
                println!(
                    "actor {}: {} agents, {} multiply-adds each\nmicros_per_forward {:.2}\nbaseline_micros_per_forward {:.2}\nspeedup_vs_baseline {:.2}\nburn_micros_per_forward {:.2}\nspeedup_vs_burn {:.2}",
                    b.arch,
                    b.agents,
                    b.macs_per_actor,
                    b.micros_per_forward,
                    b.baseline_micros_per_forward,
                    b.speedup_vs_baseline,
                    b.burn_micros_per_forward,
                    b.speedup_vs_burn
                );
            }
        }
        Command::Bench(BenchCommand::Train { algo, baseline, episodes, profile, device, json, env }) => {
            let device = device_of(&device)?;
            let b = bench::train(algo, baseline, &env.resolve(None)?, episodes, &device, profile)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b)?);
            } else {
                for r in [&b.learner, &b.baseline] {
                    println!(
                        "{}: {} episodes, {} env steps, {} updates in {:.1} s\n  env_steps_per_sec {:.0}\n  rollout_env_steps_per_sec {:.0}",
                        r.algo,
                        r.episodes,
                        r.env_steps,
                        r.updates,
                        r.seconds,
                        r.env_steps_per_sec,
                        r.rollout_env_steps_per_sec
                    );
                }
                println!(
                    "speedup_vs_baseline {:.2}\nrollout_speedup_vs_baseline {:.2}",
                    b.speedup_vs_baseline, b.rollout_speedup_vs_baseline
                );
                if let Some(p) = &b.profile {
                    println!(
                        "\nprofile of the {} run ({:.1} s of wall time):\n{}",
                        b.learner.algo,
                        p.wall_seconds,
                        p.table()
                    );
                }
            }
        }
        Command::Bench(BenchCommand::Update { algo, preset, batch, updates, device, json, env }) => {
            let device = device_of(&device)?;
            let b = bench::update(&preset.config(algo), &env.resolve(None)?, batch, updates, &device)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b)?);
            } else {
                println!(
                    "update {}: {} agents, {}-float observations, batch {}\nms_per_update {:.1}\nmin_ms {:.1}\nmax_ms {:.1}",
                    b.algo, b.agents, b.obs_dim, b.batch, b.ms_per_update, b.min_ms, b.max_ms
                );
                if let (Some(f), Some(g), Some(r)) = (b.flops_per_update, b.gflops, b.fraction_of_peak) {
                    println!(
                        "gflop_per_update {:.3}\ngflops {g:.1}\npeak_gflops {:.1}\nfraction_of_peak {r:.2}",
                        f / 1e9,
                        b.peak_gflops
                    );
                }
                for g in &b.gemm {
                    println!("  matmul [{} x {}] x [{} x {}]: {:.1} GFLOP/s", g.m, g.k, g.k, g.n, g.gflops);
                }
            }
        }
        Command::PolicyInit { arch, seed, out, env } => {
            let (a, name) = arch_of(arch);
            let file = init::random_policy(a, name, env.resolve(None)?, seed)?;
            io::write_policy(&out, &file)?;
            println!("wrote {} untrained {name} actors to {}", file.actors.len(), out.display());
        }
        Command::Compare(a) => {
            let report = fmaac_trainer::compare::compare(&a.runs, &a.out, &a.flags.options(a.quiet))?;
            print_comparison(&report);
        }
        Command::Experiment(a) => {
            let exp = a.experiment;
            let mut env = a.env.resolve(Some(a.episode_len))?;
            env.obs_scaling = ObsScaling::Scaled;
            let opts = fmaac_trainer::experiment::ExperimentOptions {
                episodes: a.episodes,
                seeds: a.seeds.clone(),
                out: a.out.clone().unwrap_or_else(|| exp.default_out()),
                env,
                envs: a.envs,
                parallel: a.jobs,
                progress: !a.quiet,
                device: device_of(&a.device)?,
                compare: a.flags.options(a.quiet),
                with: a.with.clone(),
            };
            // The command is recorded only for an experiment that can run.
            fmaac_trainer::experiment::validate(exp, &opts)?;
            let command: Vec<String> = std::iter::once("trainer".to_string()).chain(std::env::args().skip(1)).collect();
            io::write_atomic(&opts.out.join("command.txt"), format!("{}\n", command.join(" ")).as_bytes())?;
            let report = fmaac_trainer::experiment::run(exp, &opts)?;
            print_comparison(&report);
        }
        Command::Inspect { policy } => {
            let file = io::read_policy(&policy)?;
            println!("{}", serde_json::to_string_pretty(&file.meta)?);
        }
        Command::Export { run, checkpoint, out } => {
            let file = fmaac_trainer::train::export::export(&run, &checkpoint, &out, &burn::tensor::Device::flex())?;
            println!(
                "wrote {} ({}, seed {}, {} episodes, {} actor(s))",
                out.display(),
                file.meta.algorithm,
                file.meta.seed,
                file.meta.episodes,
                file.actors.len()
            );
        }
        Command::Select(a) => {
            if a.out.exists() {
                anyhow::bail!("{} already exists; choose another --out or remove it first", a.out.display());
            }
            let base = a.env.resolve(Some(a.steps))?;
            let opts = fmaac_trainer::train::select::SelectOptions {
                episodes: a.episodes,
                seed: a.seed,
                max_collisions: a.max_collisions,
                from_episode: a.from_episode,
                quiet: a.quiet,
            };
            let (selection, file) =
                fmaac_trainer::train::select::select(&a.run, &base, &opts, &burn::tensor::Device::flex())?;
            io::write_policy(&a.out, &file)?;
            if a.json {
                println!("{}", serde_json::to_string_pretty(&selection)?);
            } else {
                print!("{}", selection.to_markdown());
                println!("\nwrote {} (episode {})", a.out.display(), selection.candidates[selection.chosen].episodes);
            }
        }
        Command::Summarize { runs, last, json } => {
            let rows = runs.iter().map(|r| fmaac_trainer::summarize::summarize(r, last)).collect::<Result<Vec<_>>>()?;
            if json {
                println!("{}", serde_json::to_string_pretty(&rows)?);
            } else {
                print!("{}", fmaac_trainer::summarize::markdown(&rows));
            }
        }
        Command::Diagnose { run, episodes, states, rollouts, seed, checkpoint, json } => {
            let opts = fmaac_trainer::diagnose::DiagnoseOptions {
                episodes,
                states_per_episode: states,
                rollouts,
                seed,
                checkpoint,
            };
            let r = fmaac_trainer::fpenv::with_flushed_denormals(|| {
                fmaac_trainer::diagnose::diagnose(&run, &opts, &burn::tensor::Device::flex())
            })?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "critic of {} after {} episodes, on {} (state, UAV) samples",
                    run.display(),
                    r.episodes_trained,
                    r.samples.len()
                );
                println!(
                    "  returns over {} decisions, alpha {:.4}, reward normaliser mean {:.3} std {:.3}, \
                     collision charge {}",
                    r.horizon, r.alpha, r.reward_mean, r.reward_std, r.collision_penalty
                );
                println!(
                    "  mean Q {:.3}   mean Monte-Carlo return {:.3}   bias (Q - MC) {:+.3}",
                    r.mean_q, r.mean_mc, r.bias
                );
                println!(
                    "  RMSE {:.3}   correlation {:.3}   spread of the returns {:.3}",
                    r.rmse, r.correlation, r.mc_spread
                );
                println!(
                    "  noise of a return estimate (mean s.e.) {:.3}   spread of Q over a UAV's 7 actions {:.3}",
                    r.mean_mc_se, r.mean_q_spread
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `trainer train ARGS`, parsed.
    fn train_args(args: &[&str]) -> Result<Box<TrainArgs>, clap::Error> {
        let argv = ["trainer", "train"].into_iter().chain(args.iter().copied());
        let Command::Train(t) = Cli::try_parse_from(argv)?.command else { unreachable!("a train command") };
        Ok(t)
    }

    /// `trainer train ARGS`'s resolved config.
    fn train_config(args: &[&str]) -> TrainConfig {
        train_args(args).unwrap().config().unwrap()
    }

    /// A bare `trainer train` runs the documented pairs protocol with the
    /// pair lever, team reward off and its kept checkpoints, and `--preset
    /// paper` still runs the paper's.
    #[test]
    fn train_defaults_to_the_pairdrive_protocol_and_keeps_the_papers() {
        let default = train_config(&[]);
        let spelled_out = "--preset five-uav-pairs --pair-drives-cube --team-reward 0 --keep-checkpoints-every 250";
        assert_eq!(default, train_config(&spelled_out.split(' ').collect::<Vec<_>>()));
        assert!(default.env.pair_drives_cube && default.episodes == 10_000 && default.decision_period == 5);
        assert_eq!((default.team_reward, default.keep_checkpoints_every), (0.0, 250));
        assert_eq!(default.algo, Algo::Fmaac);
        let paper = train_config(&["--preset", "paper"]);
        assert_eq!(paper, TrainConfig { env: paper.env.clone(), ..TrainConfig::paper(Algo::Fmaac) });
        assert!(!paper.env.pair_drives_cube && paper.episodes == 20_000 && paper.decision_period == 1);
        assert!(!train_config(&["--preset", "five-uav-pairs"]).env.pair_drives_cube);
        // The scene's flags apply over the preset's, which keeps its lever.
        let small = train_config(&["--agents", "3", "--buildings", "0"]);
        assert!(small.env.pair_drives_cube && small.env.num_agents == 3 && small.env.num_buildings == 0);
    }

    /// The ablation's off-switches undo exactly the preset's sharing and
    /// learned temperature, and say so when asked of a learner without them.
    #[test]
    fn no_share_and_fixed_temperature_switch_off_the_presets_levers() {
        let maac = |c: TrainConfig| match c.hyper {
            Hyper::Maac(h) => h,
            _ => unreachable!("F-MAAC is a MAAC learner"),
        };
        let default = maac(train_config(&[]));
        assert!(default.shared && default.target_entropy == Some(1.0));
        let no_share = maac(train_config(&["--no-share"]));
        assert_eq!(no_share, fmaac_trainer::maac::MaacHyper { shared: false, ..default.clone() });
        let fixed = maac(train_config(&["--fixed-temperature"]));
        assert_eq!(fixed, fmaac_trainer::maac::MaacHyper { target_entropy: None, ..default });
        assert!(train_args(&["--share", "--no-share"]).is_err());
        assert!(train_args(&["--target-entropy", "1", "--fixed-temperature"]).is_err());
        let ddpg = train_args(&["--algo", "ddpg", "--no-share"]).unwrap();
        assert!(ddpg.config().unwrap_err().to_string().contains("--no-share"));
    }

    /// `--collision-penalty 0` drops the preset's late charge, schedule and
    /// all, and nothing else; a schedule asked for beside it is refused.
    #[test]
    fn collision_penalty_zero_switches_off_the_presets_charge() {
        let default = train_config(&[]);
        assert!(default.collision_penalty > 0.0 && default.collision_penalty_from > 0);
        let off = train_config(&["--collision-penalty", "0"]);
        let expected =
            TrainConfig { collision_penalty: 0.0, collision_penalty_from: 0, collision_penalty_ramp: 0, ..default };
        assert_eq!(off, expected);
        let scheduled = train_args(&["--collision-penalty", "0", "--collision-penalty-from", "100"]).unwrap();
        assert!(scheduled.config().unwrap_err().to_string().contains("--collision-penalty-from"));
    }
}
