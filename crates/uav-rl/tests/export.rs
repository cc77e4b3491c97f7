//! The exporters on hand-built policies: tanh hidden layers (which no default actor has),
//! every head, and the directory rules, without the `uav` binary.

use std::path::{Path, PathBuf};
use std::process::Command;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use uav_rl::export::{ExportFormat, ExportNet, TestVectors, check, export_run, policies_of};
use uav_rl::nn::{Activation, Mlp};
use uav_rl::policy::{POLICY_FORMAT_VERSION, Policy, PolicyHead, PolicyMeta, save_policy};

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("export").join(name);
    if d.exists() {
        std::fs::remove_dir_all(&d).unwrap();
    }
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A policy with tanh hidden layers, saved into `dir`.
fn save(dir: &Path, head: PolicyHead, seed: u64) {
    let (obs, act) = (5, 2);
    let out = match head {
        PolicyHead::Deterministic => act,
        PolicyHead::SquashedGaussianMean => 2 * act,
        PolicyHead::Argmax => 6,
    };
    let last = if head == PolicyHead::Deterministic { Activation::Tanh } else { Activation::Identity };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Larger weights than the initialisation's, so the tanh layers see their whole range.
    let mut net = Mlp::new(&[obs, 24, 9, out], Activation::Tanh, last, &mut rng);
    net.params_mut().iter_mut().for_each(|p| *p *= 6.0);
    let action_dim = if head == PolicyHead::Argmax { 1 } else { act };
    let (low, high) =
        if head == PolicyHead::Argmax { (vec![0.0], vec![5.0]) } else { (vec![-3.0, 0.5], vec![1.0, 4.0]) };
    let meta = PolicyMeta {
        format_version: POLICY_FORMAT_VERSION,
        task: "test".into(),
        algorithm: "none".into(),
        seed,
        obs_dim: obs,
        action_dim,
        layers: net.layers().to_vec(),
        head,
        action_low: low,
        action_high: high,
        config: serde_json::json!({}),
        weights_digest: None,
    };
    std::fs::create_dir_all(dir).unwrap();
    save_policy(&dir.join("policy"), &net, &meta).unwrap();
}

fn have_cc() -> bool {
    let found = Command::new("cc").arg("--version").output().is_ok();
    if !found {
        assert!(
            std::env::var("UAV_REQUIRE_EMBEDDED").as_deref() != Ok("1"),
            "`cc` not found and UAV_REQUIRE_EMBEDDED=1"
        );
        eprintln!("`cc` not found: the C build of the export is skipped");
    }
    found
}

#[test]
fn c_export_of_tanh_layers_and_every_head_is_the_exported_pass_bit_for_bit() {
    for (i, head) in
        [PolicyHead::Deterministic, PolicyHead::SquashedGaussianMean, PolicyHead::Argmax].into_iter().enumerate()
    {
        let run = scratch(&format!("run-{i}"));
        save(&run, head, 10 + i as u64);
        let out = run.join("c");
        let report = export_run(&run, ExportFormat::C, &out).unwrap();
        assert_eq!(report.policies.len(), 1);
        let mut policy = Policy::load(&run).unwrap();
        let net = ExportNet::from_policy(&policy, &run).unwrap();
        if head == PolicyHead::SquashedGaussianMean {
            assert_eq!(net.layers[2].outputs, 2, "the log-deviation rows are left out");
        }
        let vectors = TestVectors::generate(&net, &mut policy, 1000);
        assert!(vectors.max_deviation() < 1e-5, "{head:?}: {}", vectors.max_deviation());
        if !have_cc() {
            continue;
        }
        let main = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/embedded/vectors_main.c");
        let exe = out.join("vectors");
        let status = Command::new("cc")
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-I"])
            .arg(&out)
            .args([out.join("uav_policy.c"), out.join("uav_policy_test.c"), main])
            .arg("-o")
            .arg(&exe)
            .status()
            .unwrap();
        assert!(status.success(), "{head:?}: the C export does not build");
        let stdout = String::from_utf8(Command::new(&exe).output().unwrap().stdout).unwrap();
        assert!(stdout.ends_with("self_test 0\n"), "{head:?}: {}", &stdout[stdout.len().saturating_sub(200)..]);
        let mut rows = 0;
        for (line, want) in stdout.lines().zip(vectors.actions.chunks_exact(vectors.action_dim)) {
            let got: Vec<f32> =
                line.split_whitespace().skip(1).map(|h| f32::from_bits(u32::from_str_radix(h, 16).unwrap())).collect();
            assert_eq!(got.len(), want.len(), "{line}");
            for (g, w) in got.iter().zip(want) {
                assert!(check::same_bits(*g, *w), "{head:?} row {rows}: C {g} vs {w}");
            }
            rows += 1;
        }
        assert_eq!(rows, 1000);
        // The vectors are not degenerate: several distinct actions (indices for argmax).
        let mut distinct: Vec<u32> = vectors.actions.iter().map(|a| a.to_bits()).collect();
        distinct.sort_unstable();
        distinct.dedup();
        assert!(distinct.len() >= 3, "{head:?}: {} distinct actions", distinct.len());
    }
}

#[test]
fn a_directory_of_sub_runs_exports_each_under_its_name() {
    let dir = scratch("subruns");
    save(&dir.join("lon"), PolicyHead::SquashedGaussianMean, 1);
    save(&dir.join("lat"), PolicyHead::SquashedGaussianMean, 2);
    let found = policies_of(&dir).unwrap();
    let names: Vec<&str> = found.iter().map(|(_, n)| n.as_str()).collect();
    assert_eq!(names, ["uav_policy_lat", "uav_policy_lon"]);
    let report = export_run(&dir, ExportFormat::Rust, &dir.join("out")).unwrap();
    assert!(dir.join("out/lat/uav_policy_lat.rs").is_file() && dir.join("out/lon/uav_policy_lon_test.rs").is_file());
    assert_eq!(report.policies.len(), 2);
    // A run's own policy wins over its sub-runs (a landing run's stages).
    save(&dir, PolicyHead::Deterministic, 3);
    assert_eq!(policies_of(&dir).unwrap(), vec![(dir.clone(), "uav_policy".to_string())]);
    let empty = scratch("empty");
    let e = policies_of(&empty).unwrap_err().to_string();
    assert!(e.contains("no policy.json"), "{e}");
    assert!("verilog".parse::<ExportFormat>().unwrap_err().to_string().contains("c, rust or onnx"));
}
