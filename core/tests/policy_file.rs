//! The policy file: round trips, the golden files, and every error case.

#![allow(clippy::unwrap_used)]

use fmaac_core::nn::{Activation, Actor, ActorArch, Linear};
use fmaac_core::policy_file::{EvalSummary, FORMAT_VERSION, PolicyError, PolicyFile, PolicyMeta};
use fmaac_core::{Env, EnvConfig, EnvRng, NeuralPolicy, ObsLayout, Policy};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use safetensors::tensor::{Dtype, TensorView};

fn random_actor(arch: &ActorArch, layout: ObsLayout, rng: &mut EnvRng) -> Actor {
    let layers = arch
        .layers(&layout)
        .iter()
        .map(|s| {
            let mut l = Linear::zeros(s.in_dim, s.out_dim);
            let scale = 1.0 / (s.in_dim as f32).sqrt();
            l.weight.iter_mut().for_each(|w| *w = rng.uniform(-scale, scale));
            l.bias.iter_mut().for_each(|b| *b = rng.uniform(-0.1, 0.1));
            l
        })
        .collect();
    Actor::new(arch.clone(), layout, layers).unwrap()
}

fn policy(arch: ActorArch, agents: usize, seed: u64) -> PolicyFile {
    let env = EnvConfig { num_agents: agents, ..EnvConfig::default() };
    let layout = ObsLayout::new(env.resolved_radar_slots());
    let mut rng = EnvRng::new(seed);
    let actors = (0..agents).map(|_| random_actor(&arch, layout, &mut rng)).collect();
    let meta = PolicyMeta {
        algorithm: "fmaac".into(),
        arch,
        layout,
        obs_scaling: env.obs_scaling,
        agents_trained: agents,
        env,
        seed,
        episodes: 12,
        eval: Some(EvalSummary {
            episodes: 2,
            steps: 100,
            score_mean: 1.5,
            small_mean: 1.0,
            big_mean: 0.5,
            movement_mean: 80.0,
            collisions_mean: 2.0,
            score_per_1000m_mean: 18.75,
        }),
        decision_period: 1,
    };
    PolicyFile::new(meta, actors).unwrap()
}

fn small_fusion() -> ActorArch {
    ActorArch::Fusion { raycast: 8, ins: 4, radar: 8, hidden: 8, activation: Activation::LeakyRelu }
}

fn small_mlp() -> ActorArch {
    ActorArch::Mlp { hidden: vec![6, 5], activation: Activation::Relu }
}

/// Observations of a short scripted episode.
fn observations(agents: usize) -> Vec<f32> {
    let mut env = Env::new(EnvConfig { num_agents: agents, ..EnvConfig::default() }).unwrap();
    env.reset(5);
    for _ in 0..40 {
        env.step(&vec![fmaac_core::Action::Down; agents]).unwrap();
    }
    env.observations().to_vec()
}

fn all_logits(p: &PolicyFile, obs: &[f32]) -> Vec<f32> {
    let layout = p.meta.layout;
    let mut policy = NeuralPolicy::new(p.actors.clone());
    let mut out = vec![0.0; 7];
    let mut all = Vec::new();
    for (u, row) in obs.chunks_exact(layout.len()).enumerate() {
        policy.logits(u, row, &mut out);
        all.extend_from_slice(&out);
    }
    all
}

#[test]
fn write_then_read_gives_the_same_actors_and_logits() {
    for arch in [ActorArch::fusion(), ActorArch::maac(), small_mlp()] {
        let p = policy(arch.clone(), 5, 9);
        let bytes = p.to_bytes().unwrap();
        let back = PolicyFile::from_bytes(&bytes).unwrap();
        assert_eq!(back, p, "{arch:?}");
        let obs = observations(5);
        assert_eq!(all_logits(&back, &obs), all_logits(&p, &obs));
    }
}

/// One policy gives one sequence of bytes, however many times it is
/// written: safetensors' metadata map has a new order each time, and the
/// header is written sorted.
#[test]
fn the_same_policy_is_always_the_same_bytes() {
    let p = policy(small_fusion(), 3, 4);
    let first = p.to_bytes().unwrap();
    for _ in 0..20 {
        assert!(p.to_bytes().unwrap() == first);
    }
    assert_eq!(u64::from_le_bytes(first[..8].try_into().unwrap()) % 8, 0, "the header stays 8-byte padded");
    assert_eq!(PolicyFile::from_bytes(&first).unwrap(), p);
}

#[test]
fn more_uavs_than_actors_reuse_them_round_robin() {
    let p = policy(small_fusion(), 2, 3);
    let layout = p.meta.layout;
    let row = &observations(2)[..layout.len()];
    let batch: Vec<f32> = (0..5).flat_map(|_| row.iter().copied()).collect();
    let mut probs = vec![0.0; 5 * 7];
    NeuralPolicy::new(p.actors.clone()).probabilities(&batch, &layout, &mut probs).unwrap();
    assert_eq!(probs[0..7], probs[14..21], "UAV 2 uses actor 0");
    assert_eq!(probs[7..14], probs[21..28], "UAV 3 uses actor 1");
    assert_ne!(probs[0..7], probs[7..14]);
    for p in probs.chunks(7) {
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    }
    // A bigger team needs the trained RADAR slot count; adapt_env sets it.
    let cfg = EnvConfig { num_agents: 8, ..EnvConfig::default() };
    assert!(matches!(p.check_env(&cfg), Err(PolicyError::Incompatible(_))));
    assert_eq!(p.check_env(&p.adapt_env(cfg)), Ok(()));
}

/// A file trained with a lever this version dropped (`partner_call`, ...)
/// fails to load with an error that names the lever and why.
#[test]
fn a_file_trained_with_a_removed_lever_says_so() {
    let bytes = policy(small_fusion(), 2, 3).to_bytes().unwrap();
    // The file's JSON header, with the lever written into the metadata's
    // env config as an earlier version wrote it.
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let mut meta: serde_json::Value = serde_json::from_str(header["__metadata__"]["policy"].as_str().unwrap()).unwrap();
    meta["env"]["partner_call"] = serde_json::Value::Bool(true);
    header["__metadata__"]["policy"] = serde_json::Value::String(meta.to_string());
    let mut text = serde_json::to_vec(&header).unwrap();
    while text.len() % 8 != 0 {
        text.push(b' ');
    }
    let mut patched = (text.len() as u64).to_le_bytes().to_vec();
    patched.extend_from_slice(&text);
    patched.extend_from_slice(&bytes[8 + n..]);
    let err = PolicyFile::from_bytes(&patched).unwrap_err().to_string();
    assert!(err.contains("partner_call") && err.contains("no longer a setting"), "{err}");
}

/// Weights that pass validation but overflow on real observations give
/// logits that are not numbers: an error that names the actor, never a
/// silent Hover or Down.
#[test]
fn logits_that_are_not_numbers_name_their_actor() {
    use fmaac_core::{ActError, ActMode, Action};
    for arch in [small_fusion(), small_mlp()] {
        let mut p = policy(arch, 2, 3);
        let a = &p.actors[1];
        // The action head's weights at the largest float: its sum over the
        // hidden features overflows. (Hidden layers would not show it: their
        // activation maps NaN and -inf to 0.)
        let mut layers = a.layers().to_vec();
        if let Some(head) = layers.last_mut() {
            head.weight.fill(f32::MAX);
        }
        p.actors[1] = Actor::new(a.arch().clone(), *a.layout(), layers).unwrap();
        let p = PolicyFile::from_bytes(&p.to_bytes().unwrap()).expect("finite weights pass validation");
        let layout = p.meta.layout;
        let batch = observations(2)[..2 * layout.len()].to_vec();
        let mut policy = NeuralPolicy::new(p.actors.clone());
        let mut probs = vec![0.0; 2 * Action::COUNT];
        let want = Err(ActError::NotANumber { uav: 1, actor: Some(1) });
        assert_eq!(policy.probabilities(&batch, &layout, &mut probs), want);
        let mut actions = [Action::Up; 2];
        let got = policy.act(&batch, &layout, ActMode::Sample, &mut EnvRng::new(1), &mut probs, &mut actions);
        assert_eq!(got, want);
        assert_eq!(actions, [Action::Up; 2], "no action was chosen");
        assert!(got.unwrap_err().to_string().contains("actor 1"));
    }
}

/// A decision period travels in the file; k = 1 (and files from before the
/// field) leave it out, so they read and write as they always did.
#[test]
fn the_decision_period_is_recorded_and_checked() {
    let mut p = policy(small_mlp(), 2, 4);
    assert_eq!(p.meta.decision_period, 1);
    let json = serde_json::to_string(&p.meta).unwrap();
    assert!(!json.contains("decision_period"), "{json}");
    p.meta.decision_period = 5;
    let back = PolicyFile::from_bytes(&p.to_bytes().unwrap()).unwrap();
    assert_eq!(back.meta.decision_period, 5);
    for bad in [0, fmaac_core::policy_file::MAX_DECISION_PERIOD + 1] {
        p.meta.decision_period = bad;
        let err = PolicyFile::from_bytes(&p.to_bytes().unwrap()).unwrap_err();
        assert!(matches!(&err, PolicyError::Inconsistent(m) if m.contains("decision_period")), "{err}");
    }
    for (name, _) in GOLDEN {
        let bytes = std::fs::read(data(&format!("{name}.safetensors"))).unwrap();
        assert_eq!(PolicyFile::from_bytes(&bytes).unwrap().meta.decision_period, 1, "{name}");
    }
}

/// `play` with a decision period asks the policy every k steps only, and
/// the held actions are what the env steps with.
#[test]
fn play_decides_every_period_and_holds_in_between() {
    use fmaac_core::{ActError, ActMode, Action, ObsLayout as Layout};
    struct Counting(usize);
    impl Policy for Counting {
        fn probabilities(&mut self, _obs: &[f32], _layout: &Layout, out: &mut [f32]) -> Result<(), ActError> {
            self.0 += 1;
            out.fill(0.0);
            // Up at odd decisions, Down at even ones.
            let a = if self.0 % 2 == 1 { Action::Up } else { Action::Down };
            for p in out.chunks_exact_mut(Action::COUNT) {
                p[a as usize] = 1.0;
            }
            Ok(())
        }
    }
    let cfg = EnvConfig { num_agents: 2, episode_len: 23, ..EnvConfig::default() };
    let (mut env, mut rng) = (Env::new(cfg.clone()).unwrap(), EnvRng::new(1));
    env.reset(3);
    let mut policy = Counting(0);
    fmaac_core::policy::play(&mut env, &mut policy, ActMode::Greedy, &mut rng, 23, 5).unwrap();
    assert_eq!(policy.0, 5, "decisions at steps 0, 5, 10, 15, 20");
    assert_eq!(env.steps(), 23);
    // The same episode stepped by hand with the held actions.
    let mut by_hand = Env::new(cfg).unwrap();
    by_hand.reset(3);
    for t in 0..23 {
        let a = if (t / 5) % 2 == 0 { Action::Up } else { Action::Down };
        by_hand.step(&[a, a]).unwrap();
    }
    assert_eq!(by_hand.world().uavs[0].position, env.world().uavs[0].position);
    assert_eq!(by_hand.metrics().returns, env.metrics().returns);
    assert!(fmaac_core::policy::decides_at(10, 5) && !fmaac_core::policy::decides_at(11, 5));
    assert!(fmaac_core::policy::decides_at(7, 1) && fmaac_core::policy::decides_at(7, 0));
}

/// The golden files: written by version 1 of the format and read by every
/// later version, with the logits they must still give.
type Golden = (&'static str, fn() -> ActorArch);
const GOLDEN: [Golden; 2] = [("golden-fusion-v1", small_fusion), ("golden-mlp-v1", small_mlp)];

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

#[test]
fn golden_files_still_read_with_their_logits() {
    for (name, _) in GOLDEN {
        let bytes = std::fs::read(data(&format!("{name}.safetensors"))).unwrap();
        let p = PolicyFile::from_bytes(&bytes).unwrap();
        assert_eq!((p.meta.agents_trained, p.meta.seed, p.meta.episodes), (2, 77, 12), "{name}");
        let expected: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(data(&format!("{name}.json"))).unwrap()).unwrap();
        let obs: Vec<f32> = serde_json::from_value(expected["observations"].clone()).unwrap();
        let want: Vec<f32> = serde_json::from_value(expected["logits"].clone()).unwrap();
        let got = all_logits(&p, &obs);
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() <= 1e-6 * w.abs().max(1.0), "{name}: {g} vs {w}");
        }
    }
}

/// Rewrites the golden files; run by hand with `--ignored` only when the
/// format version changes (and then add new files, keep the old ones).
#[test]
#[ignore]
fn write_golden_files() {
    for (name, arch) in GOLDEN {
        let p = policy(arch(), 2, 77);
        std::fs::write(data(&format!("{name}.safetensors")), p.to_bytes().unwrap()).unwrap();
        let obs = observations(2);
        let json = serde_json::json!({ "observations": obs, "logits": all_logits(&p, &obs) });
        std::fs::write(data(&format!("{name}.json")), serde_json::to_string_pretty(&json).unwrap()).unwrap();
    }
}

/// A SafeTensors file with these tensors and metadata entries.
fn container(tensors: &[(&str, Dtype, Vec<usize>, Vec<u8>)], meta: &[(&str, String)]) -> Vec<u8> {
    let views: Vec<(String, TensorView<'_>)> =
        tensors.iter().map(|(n, d, s, b)| (n.to_string(), TensorView::new(*d, s.clone(), b).unwrap())).collect();
    let md = (!meta.is_empty()).then(|| meta.iter().map(|(k, v)| (k.to_string(), v.clone())).collect());
    safetensors::serialize(views, md).unwrap()
}

/// The tensors and metadata of a valid file, to break one piece at a time.
type Tensors = Vec<(String, Dtype, Vec<usize>, Vec<u8>)>;

fn parts(p: &PolicyFile) -> (Tensors, Vec<(&'static str, String)>) {
    let st = p.to_bytes().unwrap();
    let parsed = safetensors::SafeTensors::deserialize(&st).unwrap();
    let mut tensors: Vec<_> =
        parsed.tensors().into_iter().map(|(n, t)| (n, t.dtype(), t.shape().to_vec(), t.data().to_vec())).collect();
    tensors.sort_by(|a, b| a.0.cmp(&b.0));
    let meta = vec![
        ("format", "fmaac-policy".to_string()),
        ("format_version", FORMAT_VERSION.to_string()),
        ("policy", serde_json::to_string(&p.meta).unwrap()),
    ];
    (tensors, meta)
}

fn rebuild(t: &[(String, Dtype, Vec<usize>, Vec<u8>)], m: &[(&str, String)]) -> Vec<u8> {
    let t: Vec<_> = t.iter().map(|(n, d, s, b)| (n.as_str(), *d, s.clone(), b.clone())).collect();
    container(&t, m)
}

#[test]
fn every_kind_of_bad_file_gets_its_own_clear_error() {
    let p = policy(small_fusion(), 2, 1);
    let good = p.to_bytes().unwrap();
    let (tensors, meta) = parts(&p);
    let read = |b: &[u8]| PolicyFile::from_bytes(b).unwrap_err();

    assert!(matches!(read(b""), PolicyError::Container(_)));
    assert!(matches!(read(&good[..good.len() - 3]), PolicyError::Container(_)), "truncated");
    assert!(matches!(read(&good[..20]), PolicyError::Container(_)), "truncated header");
    assert_eq!(read(&container(&[("w", Dtype::F32, vec![1], vec![0; 4])], &[])), PolicyError::NotAPolicy);
    assert_eq!(read(&rebuild(&tensors, &[("format", "other".into())])), PolicyError::NotAPolicy);

    let mut m = meta.clone();
    m[1].1 = "2".into();
    assert_eq!(read(&rebuild(&tensors, &m)), PolicyError::Version { found: "2".into() });

    let mut m = meta.clone();
    m[2].1 = "{\"algorithm\": 3}".into();
    assert!(matches!(read(&rebuild(&tensors, &m)), PolicyError::Metadata(_)));

    let mut bad_meta = p.meta.clone();
    bad_meta.layout = ObsLayout::new(3);
    let mut m = meta.clone();
    m[2].1 = serde_json::to_string(&bad_meta).unwrap();
    let e = read(&rebuild(&tensors, &m));
    assert!(matches!(&e, PolicyError::Inconsistent(s) if s.contains("layout")), "{e}");

    let missing: Vec<_> = tensors.iter().filter(|t| t.0 != "actor1.radar.weight").cloned().collect();
    assert_eq!(read(&rebuild(&missing, &meta)), PolicyError::MissingTensor("actor1.radar.weight".into()));

    let mut t = tensors.clone();
    let i = t.iter().position(|t| t.0 == "actor0.fc.bias").unwrap();
    t[i].1 = Dtype::F64;
    t[i].2 = vec![4];
    assert!(matches!(read(&rebuild(&t, &meta)), PolicyError::Dtype { .. }));

    let mut t = tensors.clone();
    let i = t.iter().position(|t| t.0 == "actor0.ray.weight").unwrap();
    t[i].2 = vec![t[i].2[1], t[i].2[0]];
    let e = read(&rebuild(&t, &meta));
    assert_eq!(e, PolicyError::Shape { name: "actor0.ray.weight".into(), expected: vec![27, 8], found: vec![8, 27] });
    assert!(e.to_string().contains("[8, 27]"), "{e}");

    let mut t = tensors.clone();
    let i = t.iter().position(|t| t.0 == "actor1.out.weight").unwrap();
    t[i].3[4..8].copy_from_slice(&f32::NAN.to_le_bytes());
    assert_eq!(read(&rebuild(&t, &meta)), PolicyError::NonFinite { name: "actor1.out.weight".into() });

    let mut t = tensors.clone();
    t.push(("actor2.out.bias".into(), Dtype::F32, vec![7], vec![0; 28]));
    assert_eq!(read(&rebuild(&t, &meta)), PolicyError::UnexpectedTensor("actor2.out.bias".into()));

    // Every message names the problem.
    assert!(PolicyError::NotAPolicy.to_string().contains("policy"), "{}", PolicyError::NotAPolicy);
    let missing = PolicyError::MissingTensor("actor3.out.bias".into()).to_string();
    assert!(missing.contains("actor3.out.bias"), "{missing}");
}

proptest! {
    // Fixed seed: the same cases on every run; failures persist beside this file.
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: RngSeed::Fixed(0x0F3A_AC02), ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let _ = PolicyFile::from_bytes(&bytes);
    }

    #[test]
    fn damaged_files_never_panic(cuts in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8), keep in any::<usize>()) {
        let good = policy(small_fusion(), 2, 4).to_bytes().unwrap();
        let mut bytes = good.clone();
        for (at, value) in cuts {
            let i = at % bytes.len();
            bytes[i] = value;
        }
        bytes.truncate(keep % (good.len() + 1));
        let _ = PolicyFile::from_bytes(&bytes);
    }
}
